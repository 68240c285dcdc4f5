"""What tests share besides fixtures: the one poll helper, service configurations, a real
Celery worker process, an API client, real swing data.  Tests import these from here, never
from a conftest file (conftest files hold fixtures and hooks only, and use these too)."""
