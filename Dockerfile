# takoage: the kite simulator's server. Build: docker build -t takoage .
# (installed editable so the app finds assets/ beside the code)
# Run:   docker run -p 8080:8080 -p 8765:8765/udp takoage      (then open http://localhost:8080)
# A haptic device's daemon runs on the host (where the device is): its packets reach the
# container from Docker's bridge, not loopback, so it pairs with the code its kite's panel shows:
#   takoage device --backend omni --server 127.0.0.1:8765 --code CODE
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    NUMBA_CACHE_DIR=/tmp/numba-cache

WORKDIR /opt/takoage
COPY pyproject.toml README.md ./
COPY physics ./physics
COPY app ./app
COPY assets ./assets
# The numba kernels are compiled into the image's cache at build (takoage warm, about 80 s), so
# the server answers seconds after the container starts instead of compiling for 90 s first.
RUN pip install --no-cache-dir -e . \
    && takoage warm

EXPOSE 8080 8765/udp
# Inside a container the server must listen on every interface to be reachable.
CMD ["takoage", "serve", "--host", "0.0.0.0", "--port", "8080", "--device-host", "0.0.0.0", "--device-port", "8765"]
