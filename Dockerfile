# The arbench service image: the planner API (and, with the control-layer issues, the viewer).
FROM python:3.11-slim-bookworm
RUN useradd --create-home --uid 1000 arbench
WORKDIR /app
COPY pyproject.toml README.md ./
COPY arbench_workbench ./arbench_workbench
COPY assembly_service ./assembly_service
COPY fuzzy ./fuzzy
COPY skills ./skills
COPY cad_samples ./cad_samples
RUN pip install --no-cache-dir .
USER arbench
ENV ARBENCH_DATA_DIR=/data
VOLUME /data
EXPOSE 8000
CMD ["arbench", "serve", "--host", "0.0.0.0", "--port", "8000"]
