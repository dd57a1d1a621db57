# takoage: the kite simulator's server. Build: docker build -t takoage .
# (installed editable so the app finds assets/ beside the code)
# Run:   docker run -p 8080:8080 takoage      (then open http://localhost:8080)
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    NUMBA_CACHE_DIR=/tmp/numba-cache

WORKDIR /opt/takoage
COPY pyproject.toml README.md ./
COPY physics ./physics
COPY app ./app
COPY assets ./assets
RUN pip install --no-cache-dir -e . \
    && python -c "import physics.sim"

EXPOSE 8080
# Inside a container the server must listen on every interface to be reachable.
CMD ["takoage", "serve", "--host", "0.0.0.0", "--port", "8080"]
