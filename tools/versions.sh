#!/usr/bin/env bash
# The non-GUI suite on other Blender releases, each as the bpy module in an environment of its own.
#
#   tools/versions.sh ensure VERSION...   create (or reuse) the environments
#   tools/versions.sh suites VERSION...   ensure, then the suite in each: pytest -m "not gui and not versions"
#                                         (-m blender alone where only bpy differs from the pinned .venv)
#   tools/versions.sh test VERSION...     suites, then once the cross-version tests (-m versions)
#   tools/versions.sh python VERSION      print the environment's python (after ensure)
#
# VERSION is a Blender line: 4.2, 4.5, 5.0 or 5.3. 5.0 is the pinned .venv (requirements.txt,
# tools/setup.sh); the others are .venv-versions/bpy-VERSION from tools/versions/bpy-VERSION.txt,
# whose first line names the Python it needs (`# python: 3.11`). An environment is rebuilt only
# when its requirements file changes (its sha256 is kept beside it), so later runs cost nothing.
set -euo pipefail
cd "$(dirname "$0")/.."

CACHE=.venv-versions

reqs() { echo "tools/versions/bpy-$1.txt"; }
# The Python X.Y an environment's requirements file names on its first line (`# python: 3.11`).
wants_python() { sed -n 's/^# python: *\([0-9.]*\).*/\1/p' "$(reqs "$1")" | head -1; }
venv() { if [ "$1" = 5.0 ]; then echo .venv; else echo "$CACHE/bpy-$1"; fi; }

# A CPython X.Y that really runs: on PATH, or a pyenv build (pyenv's shims answer for versions
# that are installed but not selected, and then fail, so every candidate is tried).
find_python() {
  local want=$1 c
  for c in "python$want" "${PYENV_ROOT:-$HOME/.pyenv}"/versions/"$want".*/bin/"python$want" \
           /usr/bin/"python$want" /usr/local/bin/"python$want"; do
    if "$c" -c "import sys, venv, ssl; assert sys.version_info[:2] == tuple(map(int, '$want'.split('.')))" \
        >/dev/null 2>&1; then
      "$c" -c "import sys; print(sys.executable)"  # the interpreter itself, not a shim
      return 0
    fi
  done
  return 1
}

ensure() {
  local v=$1
  if [ "$v" = 5.0 ]; then
    bash tools/setup.sh >&2
    return
  fi
  local req dir want py stamp
  req=$(reqs "$v")
  [ -f "$req" ] || { echo "versions: no $req (known: 4.2 4.5 5.0 5.3)" >&2; return 2; }
  dir=$(venv "$v")
  stamp=$dir/.requirements.sha
  want=$(sha256sum "$req" | cut -d' ' -f1)
  if [ -x "$dir/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
    return 0
  fi
  local pyver
  pyver=$(wants_python "$v")
  if ! py=$(find_python "$pyver"); then
    echo "versions: bpy $v needs Python $pyver and this machine has none" \
         "(on PATH as python$pyver, or a pyenv build under ~/.pyenv/versions)" >&2
    return 3
  fi
  echo "versions: creating $dir with $py for $req (first run downloads bpy, about 300 MB)" >&2
  rm -rf "$dir"
  mkdir -p "$CACHE"
  "$py" -m venv "$dir"
  "$dir/bin/python" -m pip install -q --disable-pip-version-check -r "$req" >&2
  echo "$want" > "$stamp"
}

SUMMARY=()
run_suite() {  # run_suite VERSION [pytest args...]
  local v=$1 py start rc
  shift
  py=$(venv "$v")/bin/python
  echo "=== bpy $v: $("$py" -c 'import bpy, sys; print(bpy.app.version_string, "on Python", sys.version.split()[0])' 2>/dev/null | tail -n1) ==="
  start=$(date +%s)
  rc=0
  # Bounded: a bpy that hangs at exit (4.5 did) fails its suite instead of stalling CI.
  timeout --kill-after=30 "${SDF_SUITE_TIMEOUT:-1800}" "$py" -m pytest -q -p no:cacheprovider "$@" || rc=$?
  SUMMARY+=("bpy $v ($*): exit $rc, $(( $(date +%s) - start )) s")
  echo "=== bpy $v: exit $rc after $(( $(date +%s) - start )) s ==="
  return $rc
}

# Whether environment VERSION differs from the pinned .venv only in bpy: the same Python
# (major.minor) and every other package at the version requirements.txt pins. There the tests
# that never import bpy (not marked `blender`) would run on the very stack the pinned suite ran
# them on, so only the bpy tests run (bpy 4.2 LTS: about 290 of 2000).
only_bpy_differs() {
  local v=$1 pinned line
  [ "$v" != 5.0 ] || return 1
  pinned=$(.venv/bin/python -c 'import sys; print("%d.%d" % sys.version_info[:2])')
  [ "$(wants_python "$v")" = "$pinned" ] || return 1
  while read -r line; do
    grep -qxF "$line" requirements.txt || return 1
  done < <(grep -v '^#' "$(reqs "$v")" | grep -v '^bpy==' | sed 's/[[:space:]]*$//' | grep -v '^$')
}

suites() {
  local v
  FAILED=()
  for v in "$@"; do ensure "$v"; done
  for v in "$@"; do
    if only_bpy_differs "$v"; then
      echo "versions: bpy $v runs on the pinned suite's Python and packages but bpy: its bpy tests only (-m blender)"
      run_suite "$v" -m "blender and not gui and not versions" || FAILED+=("$v")
    else
      run_suite "$v" -m "not gui and not versions" || FAILED+=("$v")
    fi
  done
}

report() {
  printf '%s\n' "versions:" "${SUMMARY[@]/#/  }"
  if [ ${#FAILED[@]} -gt 0 ]; then
    echo "versions: failed on bpy ${FAILED[*]}" >&2
    exit 1
  fi
}

cmd=${1:-}
shift || true
[ $# -gt 0 ] || set -- 4.2 4.5 5.0 5.3
case "$cmd" in
  ensure)
    for v in "$@"; do ensure "$v"; done ;;
  python)
    echo "$(venv "$1")/bin/python" ;;
  suites)
    suites "$@"
    report ;;
  test)
    suites "$@"
    ensure 5.0
    run_suite 5.0 -m versions || FAILED+=("cross-version")
    report ;;
  *)
    sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2 ;;
esac
