# arbench: the planner API and the browser viewer, with PostgreSQL. Needs a Docker engine (not present on the
# CI machines, where tests/test_compose.py checks this file and the Dockerfile instead).
#
#   ARBENCH_API_TOKEN=$(openssl rand -hex 16) docker compose up
#
# Every setting is an environment variable with a safe default. The API binds 0.0.0.0 inside its container,
# so it requires the token (it refuses to start without one); both ports are published on the host's
# loopback only. Executions run in the API process (no separate worker).
name: arbench
services:
  db:
    image: postgres:15-bookworm
    environment:
      POSTGRES_USER: arbench
      POSTGRES_PASSWORD: ${ARBENCH_DB_PASSWORD:-arbench}
      POSTGRES_DB: arbench
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U arbench -d arbench"]
      interval: 5s
      timeout: 3s
      retries: 20

  api:
    build: .
    command: ["arbench", "serve", "--host", "0.0.0.0", "--port", "8000"]
    environment:
      ARBENCH_DATABASE_URL: postgresql+psycopg://arbench:${ARBENCH_DB_PASSWORD:-arbench}@db:5432/arbench
      ARBENCH_DATA_DIR: /data
      # Binding beyond loopback requires a token; the service refuses to start without one.
      ARBENCH_API_TOKEN: ${ARBENCH_API_TOKEN:?set ARBENCH_API_TOKEN}
      ARBENCH_VIEWER_PORT: "8080"
      # the viewer address the API hands out (viewer_url): as the host sees the published port
      ARBENCH_VIEWER_URL: ${ARBENCH_VIEWER_URL:-http://127.0.0.1:8080}
    ports:
      - "127.0.0.1:8000:8000"
      - "127.0.0.1:8080:8080"
    volumes:
      - data:/data
    depends_on:
      db:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz')"]
      interval: 10s
      timeout: 3s
      retries: 5

volumes:
  pgdata:
  data:
