# A headless image of beyond-grid: the project with its runtime extras and CPU
# torch, run as a non-root user; `beyond-grid` is the entry point and the demo
# (search MouseCats for 2 minutes, then render the program it found) the
# default command. Build from the repository root (docker/README.md):
#   docker build -f docker/Dockerfile -t beyond-grid .
FROM python:3.11-slim

# the extras installed (pyproject.toml); `--build-arg EXTRAS=all` adds the test tools
ARG EXTRAS=viz,rl,agents,cluster

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    MPLBACKEND=Agg \
    PYTHONPATH=/opt/beyond-grid

# a C++ compiler, for the packages (pybullet) that build from source where no wheel fits the
# platform; and the non-root user the image runs as
# hadolint ignore=DL3008
RUN apt-get update \
    && apt-get install -y --no-install-recommends g++ \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --create-home --uid 1000 --user-group --shell /bin/bash app

# CPU torch first, pinned, from PyTorch's CPU index: an unpinned torch pulls a multi-GB CUDA build (README.md)
RUN pip install --no-cache-dir torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu

WORKDIR /opt/beyond-grid
COPY pyproject.toml README.md ./
COPY dsl ./dsl
COPY beyond_grid ./beyond_grid
COPY beyond_grid_cli ./beyond_grid_cli
COPY synth ./synth
COPY agent_tools ./agent_tools
COPY beyond_grid_apps ./beyond_grid_apps
COPY game_specs ./game_specs
COPY experiments ./experiments
# the README's install line, with the runtime extras
RUN pip install --no-cache-dir -e ".[${EXTRAS}]"
# the native engine compiled once, at build time (about a minute), into a cache the app user
# can write (numba compiles again only on a CPU unlike the build machine's)
ENV NUMBA_CACHE_DIR=/opt/beyond-grid/numba-cache
RUN mkdir -p "$NUMBA_CACHE_DIR" \
    && python -c "from beyond_grid.native.game import ensure_compiled; ensure_compiled()" \
    && chown -R 1000:1000 "$NUMBA_CACHE_DIR"
COPY docker/entrypoint.sh /usr/local/bin/beyond-grid-entrypoint
RUN chmod 0755 /usr/local/bin/beyond-grid-entrypoint

# the non-root user (uid 1000, "app"); outputs land in /home/app/out (mount a folder there to keep them)
USER 1000:1000
WORKDIR /home/app
RUN mkdir -p /home/app/out

ENTRYPOINT ["beyond-grid-entrypoint"]
CMD ["demo"]
