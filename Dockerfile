# One image for every container of docker-compose.yml: the router, each service and the task client.
FROM python:3.11-slim
WORKDIR /srs
COPY pyproject.toml README.md ./
COPY shared ./shared
COPY services ./services
COPY harness ./harness
RUN pip install --no-cache-dir .
ENV SRS_DATA=/data
VOLUME ["/data"]
