# Scale-out deployment: PostgreSQL, Redis, one-shot migrations, the API, workers and the 3-D
# viewer (`docker-compose up --scale worker=4`).  Set DOWNSWING_ADMIN_TOKEN in the environment or
# .env; set DOWNSWING_VIEWER_PUBLIC_URL when browsers reach the viewer by another address than
# http://<dashboard host>:8080.
version: "3.8"

x-downswing-env: &downswing-env
  DOWNSWING_DATABASE_URL: postgresql+psycopg://downswing:${POSTGRES_PASSWORD:-downswing}@postgres:5432/downswing
  DOWNSWING_REDIS_URL: redis://redis:6379/0
  DOWNSWING_ADMIN_TOKEN: ${DOWNSWING_ADMIN_TOKEN:-}
  # The migrations service applies the schema once; api and workers must not race it.
  DOWNSWING_AUTO_MIGRATE: "false"
  # The key that signs 3-D viewer links, shared by the API processes and the viewer.  Left
  # unset, the first of them to start generates one in the shared volume (DATA_DIR).
  DOWNSWING_VIEWER_SECRET: ${DOWNSWING_VIEWER_SECRET:-}
  DOWNSWING_VIEWER_PUBLIC_URL: ${DOWNSWING_VIEWER_PUBLIC_URL:-}

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: downswing
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-downswing}
      POSTGRES_DB: downswing
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U downswing -d downswing"]
      interval: 5s
      timeout: 3s
      retries: 20

  redis:
    image: redis:7
    # Append-only file: queued jobs survive a Redis restart.
    command: ["redis-server", "--appendonly", "yes"]
    volumes:
      - redisdata:/data
    healthcheck:
      test: ["CMD", "redis-cli", "ping"]
      interval: 5s
      timeout: 3s
      retries: 20

  migrations:
    build: .
    image: downswing:latest
    command: ["downswing", "db", "upgrade"]
    environment: *downswing-env
    depends_on:
      postgres:
        condition: service_healthy
    restart: "no"

  api:
    image: downswing:latest
    command: ["uvicorn", "--factory", "app.main:create_app", "--host", "0.0.0.0", "--port", "8000",
              "--workers", "2"]
    environment: *downswing-env
    volumes:
      - shared:/data
    ports:
      - "8000:8000"
    depends_on:
      migrations:
        condition: service_completed_successfully
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/v1/health', timeout=3)"]
      interval: 10s
      timeout: 5s
      retries: 10
    restart: unless-stopped

  worker:
    image: downswing:latest
    # One process per container; scale with --scale worker=N.  The node name is the container's
    # host name, unique per replica, which lost-job recovery relies on.
    command: ["celery", "-A", "worker.celery_app", "worker", "--loglevel=INFO", "--concurrency=1"]
    environment: *downswing-env
    depends_on:
      migrations:
        condition: service_completed_successfully
      redis:
        condition: service_healthy
    healthcheck:
      test: ["CMD-SHELL", "celery -A worker.celery_app inspect ping -d celery@$$HOSTNAME --timeout 5"]
      interval: 30s
      timeout: 15s
      retries: 5
    # Warm shutdown lets a running job finish; longer jobs are re-queued by the next worker.
    stop_grace_period: 60s
    restart: unless-stopped

  viewer:
    image: downswing:latest
    # The 3-D viewer: opens the signed links any API process hands out, checking each against
    # the database.  One process serves every tab (each gets its own scene).
    command: ["downswing", "viewer", "--host", "0.0.0.0", "--port", "8080"]
    environment: *downswing-env
    volumes:
      - shared:/data
    ports:
      - "8080:8080"
    depends_on:
      migrations:
        condition: service_completed_successfully
    healthcheck:
      test: ["CMD", "python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8080/', timeout=3)"]
      interval: 10s
      timeout: 5s
      retries: 10
    restart: unless-stopped

volumes:
  pgdata:
  redisdata:
  shared:
