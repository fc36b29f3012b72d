# parex on Debian 12: the same setup and build scripts as a bare machine.
# Build from the repository root:  docker build -f docker/Dockerfile -t parex .
FROM debian:12
RUN apt-get update && apt-get install -y --no-install-recommends sudo ca-certificates && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/parex
COPY . .
RUN bash scripts/setup && bash scripts/build && rm -rf build/fuzz build/fuzz-work
ENV PATH=/opt/parex/build/bin:$PATH
CMD ["parex-plan", "--help"]
