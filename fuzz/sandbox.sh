#!/usr/bin/env bash
# Runs a command in a private mount namespace where every file system is read-only except a fresh,
# empty /tmp (tmpfs) and fuzz/corpus and fuzz/artifacts. The run_folder target needs it: a
# corrupted run folder can make report or merge write where it points (`/abs/path`, `../..`), and
# a fuzzer finds such inputs; here those writes fail with "Read-only file system" instead of
# damaging the checkout or the machine. Needs unshare (util-linux) and either root or
# unprivileged user namespaces. Usage: fuzz/sandbox.sh COMMAND [ARGS...]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
case "$here/" in
  /tmp/*)
    # The sandbox mounts a fresh /tmp, which would hide this checkout (its corpus and binaries).
    echo "sandbox.sh: the checkout lies under /tmp ($here), which the sandbox replaces; clone it elsewhere" >&2
    exit 2
    ;;
esac
if [ "${CULLBENCH_FUZZ_SANDBOX:-}" != inside ]; then
  mkdir -p "$here/corpus" "$here/artifacts"
  if [ "$(id -u)" = 0 ]; then
    ns=(unshare --mount --propagation private)
  else
    ns=(unshare --user --map-root-user --mount --propagation private)
  fi
  exec env CULLBENCH_FUZZ_SANDBOX=inside "${ns[@]}" -- "$0" "$@"
fi
# Inside the namespace: nothing below propagates to the rest of the machine. `remount,bind`
# changes this namespace's mount flags only, never the file system itself.
while read -r _ mp _; do
  mp="$(printf '%b' "$mp")"
  case "$mp" in /proc/* | /sys/* | /dev/*) continue ;; esac
  mount -o remount,bind,ro "$mp" 2>/dev/null || true
done </proc/self/mounts
if touch "$here/.sandbox-check" 2>/dev/null; then
  rm -f "$here/.sandbox-check"
  echo "sandbox.sh: could not make $here read-only" >&2
  exit 2
fi
mount -t tmpfs -o size=1g,mode=1777 cullbench-fuzz-tmp /tmp
for d in "$here/corpus" "$here/artifacts"; do
  mount --bind "$d" "$d"
  mount -o remount,bind,rw "$d"
done
export TMPDIR=/tmp
exec "$@"
