# arbench: the planner service with PostgreSQL. Needs a Docker engine (not present on the CI machines,
# where tests/test_compose.py checks this file instead).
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

  service:
    build: .
    command: ["arbench", "serve", "--host", "0.0.0.0", "--port", "8000"]
    environment:
      ARBENCH_DATABASE_URL: postgresql+psycopg://arbench:${ARBENCH_DB_PASSWORD:-arbench}@db:5432/arbench
      ARBENCH_DATA_DIR: /data
      # Binding beyond loopback requires a token; the service refuses to start without one.
      ARBENCH_API_TOKEN: ${ARBENCH_API_TOKEN:?set ARBENCH_API_TOKEN}
    ports:
      - "127.0.0.1:8000:8000"
    volumes:
      - meshes:/data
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
  meshes:
