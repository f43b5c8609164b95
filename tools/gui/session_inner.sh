#!/bin/bash
# Runs INSIDE the trixie chroot (run_session.py starts it through chroot.sh exec):
#   session_inner.sh SESSION_DIR TIMEOUT_S SCREEN [BLEND]
# Xvfb, then the extension installed the way a user installs a zip, then Blender with the
# session's script. Every step has a timeout so a stuck Blender or X server cannot hang CI.
set -u
S=$1; T=$2; SCREEN=$3; BLEND=${4:-}
cd "$S"
# A HOME per session: the extension install, saved preferences and Blender's caches start from
# nothing each time, like a fresh user account, and never leak between tests (TMPDIR likewise:
# Blender writes quit.blend there).
export HOME="$S/home" TMPDIR="$S/tmp"
mkdir -p "$HOME" "$TMPDIR"
stamp() { echo "$(date +%s.%N) $*" >> "$S/timings.txt"; }
stamp start

# -displayfd lets Xvfb pick a free display number: the abstract X socket namespace is shared
# with the host (and other sessions), so a fixed :7 could collide.
Xvfb -displayfd 3 -screen 0 "$SCREEN" -nolisten tcp 3>"$S/display" >"$S/xvfb.log" 2>&1 &
XPID=$!
BPID=
cleanup() {
  [ -n "$BPID" ] && kill -9 "$BPID" 2>/dev/null
  kill "$XPID" 2>/dev/null
  for _ in $(seq 20); do kill -0 "$XPID" 2>/dev/null || break; sleep 0.1; done
  kill -9 "$XPID" 2>/dev/null
  wait 2>/dev/null
}
trap cleanup EXIT
trap 'exit 143' TERM INT
for _ in $(seq 100); do [ -s "$S/display" ] && break; sleep 0.1; done
[ -s "$S/display" ] || { echo "session_inner: Xvfb did not start" >&2; cat "$S/xvfb.log" >&2; exit 3; }
export DISPLAY=":$(head -n1 "$S/display")"
stamp xvfb "$DISPLAY"

timeout -k 5 120 blender --command extension install-file -r user_default -e "$S/ext.zip" \
  >"$S/install.log" 2>&1
rc=$?
stamp installed "$rc"
[ $rc = 0 ] || { echo "session_inner: extension install failed (rc $rc)" >&2; exit 4; }

# No --factory-startup: it would ignore the preferences the install just saved (the extension
# would not be enabled). Backgrounded + wait so the TERM trap can fire while Blender runs.
timeout -k 5 "$T" blender ${BLEND:+"$BLEND"} --python "$S/wrapper.py" >"$S/blender.log" 2>&1 &
BPID=$!
wait $BPID
rc=$?
BPID=
stamp blender "$rc"
exit $rc
