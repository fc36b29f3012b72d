# parex on Debian 12, one image for every role (executor, daemon, agent, spy, ctl, keys).
# Build from the repository root:  docker build -f docker/Dockerfile -t parex .
# The build stage calls the same scripts CI proves on a bare machine; the runtime stage keeps
# only the runtime libraries and build/bin/. (Not built on the machines parex is developed on:
# their container runtime is refused setrlimit. Every step is a call of those scripts.)

FROM debian:12 AS build
RUN apt-get update && apt-get install -y --no-install-recommends sudo ca-certificates && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/parex
COPY . .
RUN bash scripts/setup && bash scripts/build -DPAREX_BUILD_FUZZERS=OFF -DPAREX_BUILD_TESTS=OFF

FROM debian:12 AS runtime
# The shared libraries build/bin/ links against, from Debian, without the toolchain.
RUN apt-get update && apt-get install -y --no-install-recommends \
      libfastrtps2.9 libfastcdr1 libddsc0debian libyaml-cpp0.7 libspdlog1.10 libfmt9 libtinyxml2-9 \
      libzmq5 libcpp-httplib0.11 openssl fastdds-tools ca-certificates \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/parex/build/bin/ /opt/parex/bin/
COPY --from=build /opt/parex/configs/ /opt/parex/configs/
ENV PATH=/opt/parex/bin:$PATH
WORKDIR /opt/parex
CMD ["parex-plan", "--help"]
