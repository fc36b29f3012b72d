# parex on Debian 12, one image for every role (executor, daemon, agent, spy, ctl, keys).
# Build from the repository root:  docker build -f docker/Dockerfile -t parex .
# (scripts/image builds it with buildah where no container runtime works, and smoke-tests it.)
# The build stage calls the same scripts CI proves on a bare machine and makes the Debian
# packages; the runtime stage installs the parex package with apt, which brings exactly the
# runtime libraries its Depends: name, and nothing of the toolchain.

FROM debian:12 AS build
RUN apt-get update && apt-get install -y --no-install-recommends sudo ca-certificates && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/parex
COPY . .
RUN bash scripts/setup && bash scripts/package -DPAREX_BUILD_FUZZERS=OFF -DPAREX_BUILD_TESTS=OFF

FROM debian:12 AS runtime
COPY --from=build /opt/parex/build/parex_*_amd64.deb /tmp/
RUN apt-get update && apt-get install -y --no-install-recommends /tmp/parex_*_amd64.deb openssl fastdds-tools ca-certificates \
    && rm -rf /var/lib/apt/lists/* /tmp/*.deb
# Relative paths such as configs/sciroc/fleet.yaml resolve against the installed configs.
WORKDIR /usr/share/parex
ENV PAREX_DDS_DIR=/usr/share/parex/configs/dds
CMD ["parex-plan", "--help"]
