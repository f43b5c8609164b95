#!/usr/bin/env bash
# The Debian chroots that give the GUI tests a real Blender window: trixie's Blender 4.3.2 (the
# default) and, with SDF_GUI_SUITE=sid, unstable's Blender 5.2 (Python 3.14).
#
#   tools/gui/chroot.sh ensure            create it once (cached outside the repo), print its path
#   tools/gui/chroot.sh exec CMD [ARG...] run CMD inside it with /proc, /dev, /sys mounted
#   tools/gui/chroot.sh path              print where it is (or would be)
#
# Why a chroot: this host is Debian 12, which has no Blender new enough for extensions; trixie
# packages Blender 4.3.2 and Mesa, so a minbase debootstrap (~1.5 min, ~1.4 GB) is the cheapest
# way to a windowed Blender without a GPU. Debian's testing (forky) has no Blender at present;
# unstable (sid) has 5.2, the second line, the same way (~2 min, ~1.5 GB more). They live under
# /var/cache so fresh clones and `make clean` on the same machine reuse them. SDF_GUI_CHROOT
# moves the trixie one.
#
# Exit codes: 0 ok; 77 the GUI tests cannot run here (not root, no debootstrap); 78 sid's Blender
# cannot be installed at present (unstable is between versions; retried a day later); other: failure.
set -euo pipefail

CANNOT_RUN=77
SUITE_BROKEN=78
SUITE=${SDF_GUI_SUITE:-trixie}
# libegl1 is the EGL loader (libEGL.so.1): Blender does not pull it in, and without it moderngl's
# EGL backend fails with "libEGL.so not loaded".
PACKAGES=blender,xvfb,xauth,libgl1-mesa-dri,libegl-mesa0,libegl1,imagemagick
case "$SUITE" in
  trixie) ROOT_DIR=${SDF_GUI_CHROOT:-/var/cache/sdf-raymarch/trixie-blender} ;;
  # debootstrap resolves no virtual packages: sid's Blender needs the OpenEXR library by the name
  # libopenexr-3-4-33 provides, so it is named here (unstable moves: this may need a new name).
  # python3-cattr, python3-requests: Blender 5.2's extension add-on imports cattrs and requests, which
  # the package does not pull in (without them it prints a traceback at every start).
  sid) ROOT_DIR=/var/cache/sdf-raymarch/sid-blender
       PACKAGES=$PACKAGES,libopenexr-3-4-33,python3-cattr,python3-requests ;;
  *) echo "chroot.sh: SDF_GUI_SUITE must be trixie or sid, not $SUITE" >&2; exit 2 ;;
esac
STAMP="$ROOT_DIR/.sdf-raymarch-stamp"
WANT_STAMP="suite=$SUITE packages=$PACKAGES"
FAILED_STAMP="$ROOT_DIR.failed"  # sid only: the last failed debootstrap, so CI does not retry it every run

cannot_run() { echo "GUI tests cannot run: $*"; exit $CANNOT_RUN; }

[ "$(id -u)" = 0 ] || cannot_run "they need root (debootstrap, chroot, mount); run as root or skip them"

# The mirror this host's apt already uses, so the chroot works wherever apt does (proxies, snapshot
# mirrors, no general internet). Deb822 and one-line sources are both read; the first plain Debian
# archive (not -security, not third-party) wins. SDF_GUI_MIRROR overrides.
find_mirror() {
  if [ -n "${SDF_GUI_MIRROR:-}" ]; then echo "$SDF_GUI_MIRROR"; return; fi
  local f
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.sources /etc/apt/sources.list.d/*.list; do
    [ -r "$f" ] || continue
    case "$f" in
      *.sources) awk 'tolower($1)=="uris:" {for (i=2;i<=NF;i++) print $i}' "$f" ;;
      *) awk '$1=="deb" {for (i=2;i<=NF;i++) if ($i ~ /^[a-z]+:\/\//) {print $i; break}}' "$f" ;;
    esac
  done | grep -E '/debian/?$' | head -n1
}

is_ready() { [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$WANT_STAMP" ]; }

create() {
  local mirror tmp="$ROOT_DIR.partial" t0=$SECONDS
  mirror=$(find_mirror)
  [ -n "$mirror" ] || { echo "chroot.sh: no Debian mirror in /etc/apt/sources.list*; set SDF_GUI_MIRROR" >&2; exit 1; }
  # Built beside the final path and renamed at the end, so an interrupted debootstrap never
  # looks like a finished chroot; a changed package list starts over from nothing.
  rm -rf "$tmp" "$ROOT_DIR"
  echo "chroot.sh: creating the $SUITE chroot in $ROOT_DIR from $mirror (once; about 2 to 4 minutes, 1.2 to 1.7 GB)" >&2
  debootstrap --variant=minbase --include="$PACKAGES" "$SUITE" "$tmp" "$mirror" \
      >"$ROOT_DIR.debootstrap.log" 2>&1 || {
    echo "chroot.sh: debootstrap failed; last lines of $ROOT_DIR.debootstrap.log:" >&2
    tail -n 20 "$ROOT_DIR.debootstrap.log" >&2
    if [ "$SUITE" = sid ]; then
      echo "$WANT_STAMP" > "$FAILED_STAMP"
      echo "sid's Blender cannot be installed at present (see $ROOT_DIR.debootstrap.log); retried after a day"
      exit $SUITE_BROKEN
    fi
    exit 1
  }
  rm -f "$FAILED_STAMP"
  rm -f "$tmp"/var/cache/apt/archives/*.deb  # ~300 MB nobody needs again
  echo "$WANT_STAMP" > "$tmp/.sdf-raymarch-stamp"
  mv "$tmp" "$ROOT_DIR"
  echo "chroot.sh: chroot ready in $((SECONDS - t0)) s" >&2
}

ensure() {
  if ! is_ready; then
    command -v debootstrap >/dev/null || cannot_run "debootstrap is not installed (make setup installs it)"
    if [ -f "$FAILED_STAMP" ] && [ "$(cat "$FAILED_STAMP")" = "$WANT_STAMP" ] \
        && [ -n "$(find "$FAILED_STAMP" -mmin -1440)" ]; then
      echo "sid's Blender could not be installed less than a day ago (see $ROOT_DIR.debootstrap.log)"
      exit $SUITE_BROKEN
    fi
    mkdir -p "$(dirname "$ROOT_DIR")"
    # Two test runs starting at once must not debootstrap into the same folder; the subshell
    # releases the lock when it ends.
    (
      flock 9
      is_ready || create
    ) 9>"$ROOT_DIR.lock"
  fi
  # Idempotent repairs, also for chroots made before they were added:
  # minbase has no /etc/mtab, and Blender warns "could not get a list of mounted file-systems".
  [ -e "$ROOT_DIR/etc/mtab" ] || [ -L "$ROOT_DIR/etc/mtab" ] || ln -s ../proc/self/mounts "$ROOT_DIR/etc/mtab"
}

MOUNTED=()
cleanup_mounts() {
  local i
  for ((i=${#MOUNTED[@]}-1; i>=0; i--)); do
    umount -l "${MOUNTED[$i]}" 2>/dev/null || true
  done
  MOUNTED=()
}

mount_into() {  # mount_into PATH-IN-CHROOT mount-args...
  local target="$ROOT_DIR$1"; shift
  mkdir -p "$target"
  mount "$@" "$target"
  MOUNTED+=("$target")
}

exec_in() {
  ensure
  # A private mount namespace makes the kernel drop every mount when this process ends, even on
  # SIGKILL; the trap is the cleanup on the normal path and on hosts without unshare.
  if [ -z "${SDF_GUI_IN_NS:-}" ] && command -v unshare >/dev/null \
     && unshare --mount --propagation private true 2>/dev/null; then
    SDF_GUI_IN_NS=1 exec unshare --mount --propagation private "$0" exec "$@"
  fi
  trap cleanup_mounts EXIT
  trap 'exit 143' TERM INT
  mount_into /proc -t proc proc
  mount_into /sys --bind /sys
  # Single binds, not --rbind: unmounting then can never reach the host's own submounts.
  mount_into /dev --bind /dev
  mount_into /dev/pts --bind /dev/pts
  mount_into /dev/shm -t tmpfs -o mode=1777 shm
  # A clean environment: the host's PATH, PYTHONPATH or DISPLAY mean nothing inside.
  # Not exec: the EXIT trap must still run after the command.
  local rc=0
  env -i PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME=/root \
    LANG=C.UTF-8 TERM="${TERM:-dumb}" chroot "$ROOT_DIR" "$@" || rc=$?
  return $rc
}

case "${1:-}" in
  ensure) ensure; echo "$ROOT_DIR" ;;
  exec) shift; [ $# -gt 0 ] || { echo "usage: $0 exec CMD [ARG...]" >&2; exit 2; }; exec_in "$@" ;;
  path) echo "$ROOT_DIR" ;;
  *) echo "usage: $0 ensure | exec CMD [ARG...] | path" >&2; exit 2 ;;
esac
