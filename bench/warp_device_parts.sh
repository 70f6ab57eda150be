#!/usr/bin/env bash
# warp-lang for the offline GPU machine WITH its CPU compiler (warp-clang.so), which
# bench/device_visit.sh needs to run the suite and the digest check on that machine's CPU.
#   bash bench/warp_device_parts.sh [VERSION]        (default: the Warp version installed here)
# Writes .devcarry3/ (git-ignored): wp.xz.aa, wp.xz.ab, wp.xz.ac (about 33 MB each: a call
# carries at most 64 MiB together with the working tree, about 16 MB) and setup.sh.  On the
# device, three calls made back to back (it stays warm about 30 s):
#   1. carry .devcarry3/wp.xz.aa, .devcarry3/setup.sh:  bash .devcarry3/setup.sh store
#   2. carry .devcarry3/wp.xz.ab, .devcarry3/setup.sh:  bash .devcarry3/setup.sh store
#   3. carry .devcarry3/wp.xz.ac, .devcarry3/setup.sh:  bash .devcarry3/setup.sh unpack && pip install -q
#      --no-deps --no-index --no-build-isolation --target /tmp/site . && export PYTHONPATH=/tmp/site:/tmp/wp && ...
# Takes about 8 minutes of two cores (xz -9 of 370 MB).
set -euo pipefail
root=$(git rev-parse --show-toplevel)
cd "$root"
version=${1:-$(python3 -c "import importlib.metadata as m; print(m.version('warp-lang'))" 2>/dev/null || echo 1.20.1)}
grep -qx '/.devcarry3/' .git/info/exclude 2>/dev/null || echo '/.devcarry3/' >> .git/info/exclude
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
python3 -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
  --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
  -d "$work/whl" "warp-lang==$version"
mkdir -p "$work/site"
python3 -m zipfile -e "$work"/whl/warp_lang-*.whl "$work/site"
rm -rf "$work/site/warp/tests" "$work/site/warp/examples"
(cd "$work/site" && tar cf - warp warp_lang-*.dist-info) | xz -9 -T2 > "$work/warp.tar.xz"
mkdir -p .devcarry3
rm -f .devcarry3/wp.xz.*
split -n 3 -a 2 "$work/warp.tar.xz" .devcarry3/wp.xz.
cat > .devcarry3/setup.sh <<'SH'
#!/usr/bin/env bash
# warp-lang WITH its CPU compiler, in three parts brought one call at a time (bench/warp_device_parts.sh):
#   bash .devcarry3/setup.sh store      (stores whichever .devcarry3/wp.xz.* this call carried in /tmp/wp)
#   bash .devcarry3/setup.sh unpack     (after the last part: unpacks into /tmp/wp)
set -eu
W=/tmp/wp
case "${1:-}" in
  store) mkdir -p "$W" && cp .devcarry3/wp.xz.* "$W/" && ls -la "$W" ;;
  unpack) cp .devcarry3/wp.xz.* "$W/" 2>/dev/null || true
     cat "$W"/wp.xz.a? > "$W/w.tar.xz" && python3 -c "import tarfile; tarfile.open('$W/w.tar.xz').extractall('$W')" \
       && rm -f "$W"/wp.xz.* "$W/w.tar.xz" \
       && PYTHONPATH=$W python3 -c "import warp as wp; wp.init(); print('warp', wp.__version__, wp.get_devices())" ;;
  *) echo "usage: setup.sh store|unpack" >&2; exit 2 ;;
esac
SH
chmod +x .devcarry3/setup.sh
ls -la .devcarry3
