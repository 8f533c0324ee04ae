# `docker compose up --build` from the repository root: the services are defined in
# docker/compose.yaml (needs Docker Compose 2.20 or newer for `include`). See docs/docker.md.
name: sati

include:
  - docker/compose.yaml
