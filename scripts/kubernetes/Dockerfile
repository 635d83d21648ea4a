# The dropcast image for weights.yaml, shards.yaml and merge.yaml. Build from the
# repository's root:
#   docker build -f scripts/kubernetes/Dockerfile -t REGISTRY/dropcast:VERSION .
# Shards and their merge must run one image: a merge refuses books of another version.

# Rust 1.89 or newer (edition 2024); Cargo fetches the dependencies from crates.io.
FROM rust:1-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked

FROM debian:bookworm-slim
COPY --from=build /src/target/release/dropcast /usr/local/bin/dropcast
# The scenes name their nozzle files and plant models relative to themselves: keep the
# repository's layout, at one absolute path in every pod.
COPY --from=build /src/scenes /opt/dropcast/scenes
COPY --from=build /src/assets /opt/dropcast/assets
ENTRYPOINT ["dropcast"]
