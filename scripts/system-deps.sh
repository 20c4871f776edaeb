#!/usr/bin/env bash
# System packages planhrc's optional parts need (Debian): a JRE for HermiT (ontology), a C
# compiler (owlready2 builds from source), EGL on Mesa for the physics world's cameras; with the argument `test`, also Chromium for the
# dashboard's browser tests (driven by Playwright; no browser build is downloaded).
# Installs only what is missing; quiet when everything is there.
set -euo pipefail
need=()
command -v java >/dev/null 2>&1 || need+=(default-jre-headless)
command -v gcc >/dev/null 2>&1 || need+=(gcc)
# MuJoCo's offscreen rendering (the physics world's cameras) on Mesa through EGL
for pkg in libegl1 libegl-mesa0 libgl1-mesa-dri; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "ok installed" || need+=("$pkg")
done
if [ "${1:-}" = test ]; then
  [ -x /usr/bin/chromium ] || need+=(chromium)
fi
if [ "${#need[@]}" -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    # another apt-get on the machine (a second ./dev at the same time): wait for its lock
    local_lock=(-o DPkg::Lock::Timeout=600)
    apt-get "${local_lock[@]}" update -qq \
      && DEBIAN_FRONTEND=noninteractive apt-get "${local_lock[@]}" install -y -qq "${need[@]}" >/dev/null
  else
    echo "planhrc: please install: ${need[*]}" >&2
  fi
fi
