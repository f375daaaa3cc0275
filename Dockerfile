# The arbench service image: the planner API, the executions and the browser viewer (viser serves its own
# client from the wheel: nothing is fetched at run time).
# Two stages: the contact model's C extension needs a compiler to build, the running image does not.
FROM python:3.11-slim-bookworm AS build
RUN apt-get update && apt-get install -y --no-install-recommends gcc libc6-dev && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY pyproject.toml setup.py README.md ./
COPY arbench_workbench ./arbench_workbench
COPY assembly_service ./assembly_service
COPY fuzzy ./fuzzy
COPY skills ./skills
RUN pip wheel --no-cache-dir --no-deps --wheel-dir /wheels .

FROM python:3.11-slim-bookworm
RUN useradd --create-home --uid 1000 arbench
WORKDIR /app
COPY --from=build /wheels /wheels
RUN pip install --no-cache-dir /wheels/*.whl && rm -rf /wheels
COPY cad_samples ./cad_samples
USER arbench
ENV ARBENCH_DATA_DIR=/data
VOLUME /data
EXPOSE 8000 8080
CMD ["arbench", "serve", "--host", "0.0.0.0", "--port", "8000"]
