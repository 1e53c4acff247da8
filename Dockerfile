# The image every cluster manifest runs (cluster/README.md: build, push, and what goes where).
#   docker build -t registry.example.com/rocnet:0.1.0 .                         # CPU (default)
#   docker build -t registry.example.com/rocnet:0.1.0-cuda \
#     --build-arg BASE=pytorch/pytorch:2.7.1-cuda12.6-cudnn9-runtime .           # CUDA: keeps its torch
# The wheel is installed with the pipeline extra, the process runs as an unprivileged user, and
# nothing secret is baked in: tokens and tracking URIs come from the platform at run time.
ARG BASE=python:3.12-slim

# 1. The wheel, built from the tree (no tests, runs or data: .dockerignore).
FROM python:3.12-slim AS wheel
WORKDIR /src
COPY pyproject.toml README.md ./
COPY rocnet rocnet
COPY datagen datagen
COPY pipelines pipelines
RUN pip install --no-cache-dir "setuptools==80.9.0" "wheel==0.45.1" \
    && pip wheel --no-cache-dir --no-deps --no-build-isolation -w /dist .

# 2. The runtime: the base's torch when it has one (CUDA images), else the pinned CPU wheel.
FROM ${BASE}
ARG TORCH_INDEX=https://download.pytorch.org/whl/cpu
ENV PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    RAY_USAGE_STATS_ENABLED=0 \
    MLFLOW_DISABLE_TELEMETRY=true
# Open3D's shared libraries: the base's Debian release decides their versions.
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends libusb-1.0-0 libgl1 libegl1 libx11-6 libudev1 libgomp1 \
    && rm -rf /var/lib/apt/lists/*
COPY constraints.txt /tmp/constraints.txt
RUN python -c "import torch" 2>/dev/null \
    || pip install -c /tmp/constraints.txt --index-url "${TORCH_INDEX}" torch
COPY --from=wheel /dist/ /tmp/dist/
# The wheel's own ranges (pyproject.toml) pin its dependencies.
# hadolint ignore=DL3013
RUN whl="$(ls /tmp/dist/rocnet-*.whl)" && pip install "${whl}[pipeline]" && rm -rf /tmp/dist
RUN useradd --create-home --uid 1000 --shell /usr/sbin/nologin rocnet
USER 1000
WORKDIR /home/rocnet
CMD ["rocnet", "--help"]
