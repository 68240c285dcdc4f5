# One image for every service role: api, worker, viewer, migrations (the command differs).
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_NO_CACHE_DIR=1 \
    DOWNSWING_DATA_DIR=/data
WORKDIR /srv/downswing

# Dependencies first, so code changes do not reinstall them.
COPY pyproject.toml README.md* ./
RUN mkdir -p sim app worker && touch sim/__init__.py app/__init__.py worker/__init__.py \
    && pip install . && pip uninstall -y downswing
COPY sim sim
COPY app app
COPY worker worker
COPY migrations migrations
COPY alembic.ini ./
RUN pip install --no-deps -e . && useradd --create-home downswing && mkdir -p /data \
    && chown downswing /data
USER downswing

EXPOSE 8000 8080
CMD ["uvicorn", "--factory", "app.main:create_app", "--host", "0.0.0.0", "--port", "8000"]
