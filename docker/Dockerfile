# Vantage on Debian 12. The build stage uses the same scripts as the README's quick start
# (scripts/setup --build installs the Debian packages but not the npm OpenAPI validator,
# scripts/build configures and compiles), so what the test command exercises is what the image
# runs. The runtime stage installs only the
# runtime libraries (scripts/setup --runtime, a list kept beside the build's) and checks that
# every library the binary needs resolves and that it starts. Build from the repository root:
#   docker build -f docker/Dockerfile -t vantage .
# or, without a Docker daemon: buildah bud --isolation chroot --network host -f docker/Dockerfile -t vantage .
FROM debian:12 AS build
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /src
COPY scripts/ scripts/
RUN scripts/setup --build
COPY . .
# The executable (and the OpenImageIO module it depends on): the tests and benchmarks run
# outside the image (scripts/test).
RUN rm -rf build && cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DVANTAGE_BENCH=OFF > /dev/null \
 && cmake --build build --target vantage

FROM debian:12 AS runtime
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/vantage
# Runtime libraries only: one script owns both package lists.
COPY scripts/setup scripts/setup
RUN scripts/setup --runtime && rm -rf /var/lib/apt/lists/* scripts \
 && useradd --system --home /opt/vantage --shell /usr/sbin/nologin vantage
COPY --from=build /src/build/vantage /opt/vantage/vantage
# OpenImageIO's module, opened from next to the binary when an image needs it (WebP/EXR, …).
COPY --from=build /src/build/libvantage_oiio.so /opt/vantage/libvantage_oiio.so
COPY config/vantage.json /opt/vantage/config/vantage.json
# A library missing from the runtime list fails the build here, not the first request.
RUN if ldd /opt/vantage/vantage /opt/vantage/libvantage_oiio.so | grep "not found"; then exit 1; fi \
 && /opt/vantage/vantage config > /dev/null
USER vantage
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/opt/vantage/vantage", "serve"]
CMD ["--port", "8080"]
