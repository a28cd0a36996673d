#!/usr/bin/env bash
# Offscreen rendering needs Mesa's EGL (or OSMesa), the EMG report's browser test
# Chromium and the viewer's window test Xvfb. Install them with apt-get where we can (root on Debian/Ubuntu); otherwise say
# what is missing and carry on: everything but rendering (and that test) works without them.
set -u
have() { ldconfig -p 2>/dev/null | grep -q "$1"; }
missing=()
have libEGL.so.1 || missing+=(libegl1)
have libEGL_mesa.so.0 || missing+=(libegl-mesa0 libgl1-mesa-dri)
command -v chromium >/dev/null || missing+=(chromium)
command -v Xvfb >/dev/null || missing+=(xvfb)  # the viewer's window test
[ ${#missing[@]} -eq 0 ] && exit 0
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
  echo "installing ${missing[*]} (offscreen rendering, the report's browser test)"
  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}") \
    || echo "warning: could not install ${missing[*]}; rendering (or the report's browser test) will not work" >&2
else
  echo "warning: offscreen rendering needs ${missing[*]} (e.g. sudo apt-get install ${missing[*]})" >&2
fi
exit 0
