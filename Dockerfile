# Companion-computer image: the offboard controller and the simulator.
FROM python:3.11-slim
WORKDIR /app
COPY . /app
RUN pip install --no-cache-dir .
ENTRYPOINT ["mcopter-offboard"]
CMD ["--help"]
