# One image for every container of docker-compose.yml: the router, each service and the task client.
# Versions are those of constraints.txt, the file `make` installs with too, so the image is reproducible.
FROM python:3.11-slim
WORKDIR /srs
# pybullet publishes no Linux arm64 wheel: on arm64 hosts (Apple Silicon, Graviton) pip builds it from source,
# which needs a C++ compiler. amd64 images stay without one. (Or run the amd64 image: `platform: linux/amd64`.)
RUN if [ "$(dpkg --print-architecture)" != "amd64" ]; then \
      apt-get update && apt-get install -y --no-install-recommends g++ && rm -rf /var/lib/apt/lists/*; fi
COPY pyproject.toml README.md constraints.txt ./
COPY shared ./shared
COPY services ./services
COPY harness ./harness
RUN pip install --no-cache-dir -c constraints.txt .
# State lives under /data in the named volumes docker-compose.yml mounts; no anonymous volume is declared.
ENV SRS_DATA=/data
