# One image for every service role: api, worker, viewer, migrations (the command differs).
FROM python:3.11-slim

# numba keeps its compiled kernels here: filled at build time (below), read by every container.
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 \
    DOWNSWING_DATA_DIR=/data NUMBA_CACHE_DIR=/srv/downswing/.numba-cache
WORKDIR /srv/downswing

# Dependencies first, at the versions of requirements.lock, so code changes do not reinstall them.
COPY pyproject.toml requirements.lock README.md* ./
RUN mkdir -p sim app worker && touch sim/__init__.py app/__init__.py worker/__init__.py \
    && pip install -c requirements.lock pip \
    && pip install -c requirements.lock '.[service]' && pip uninstall -y downswing
COPY sim sim
COPY app app
COPY worker worker
COPY migrations migrations
COPY alembic.ini ./
# The kernels are compiled once, here, not by the first job of every container.
RUN pip install --no-deps -e . && python -c "import sim; sim.warm_up()" \
    && useradd --create-home downswing && mkdir -p /data \
    && chown -R downswing /data "$NUMBA_CACHE_DIR"
USER downswing

EXPOSE 8000 8080
CMD ["uvicorn", "--factory", "app.main:create_app", "--host", "0.0.0.0", "--port", "8000"]
