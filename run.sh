#!/usr/bin/env bash
# Set up vsurgery in ./.venv on first use, then run the main job or the tests.
#
#   ./run.sh study [OUT] [--full]   the reference study on the shipped wrist, to its report
#                            (default OUT: out/study; --full: the study's 1.8 mm meshes)
#   ./run.sh test [ARGS]     the test suite (ARGS go to pytest)
#   ./run.sh lock            refresh requirements.lock to the newest releases, run the
#                            suite on them in a new venv, and keep the new lock only if it passes
#   ./run.sh latest [ARGS]   run the suite on the newest releases (a scratch venv), and list
#                            what differs from the lock; the lock is left as it is
#
# Set-up: Python >= 3.11 with venv; as root on Debian, the missing Debian packages
# (python3-venv, CalculiX ccx, OpenBLAS) are installed with apt-get. Python packages come
# from requirements.lock (exact versions and hashes), so that a fresh clone gets what the
# suite passed on; the venv is rebuilt when the lock or a pyproject.toml changes.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cd "$here"
venv="$here/.venv"
lock="$here/requirements.lock"
python=${PYTHON:-python3}
# The repository's own distributions, installed editable over the locked packages.
local_dists=(-e ".[test]" -e plugins/wrist -e implants/fca-plates)

say() { printf 'run.sh: %s\n' "$*" >&2; }

debian_packages() {
  # calculix-ccx: the external solver the tests cross-check against (optional for the study);
  # libopenblas0-pthread: a fast BLAS for scipy's and ccx's dense kernels; and what the
  # caller adds (the tests: chromium, which loads the report's 3-D view headless).
  local wanted=(calculix-ccx libopenblas0-pthread "$@") missing=()
  command -v "$python" >/dev/null && "$python" -c 'import venv, ensurepip' 2>/dev/null \
    || wanted+=(python3 python3-venv)
  command -v dpkg-query >/dev/null || return 0
  for p in "${wanted[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    say "installing Debian packages: ${missing[*]}"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
  else
    say "missing Debian packages (install them as root for full coverage): ${missing[*]}"
  fi
}

check_python() {
  "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
    || { say "Python 3.11 or newer is needed; $python is $("$python" --version 2>&1)"; exit 1; }
}

# venv_from_lock VENV LOCKFILE: a new venv holding exactly the lock's packages (hashes
# checked, nothing resolved), then this repository's distributions on top, editable.
venv_from_lock() {
  local target=$1 lockfile=$2
  rm -rf "$target"
  "$python" -m venv "$target"
  "$target/bin/python" -m pip install -q --require-hashes --no-deps -r "$lockfile"
  "$target/bin/python" -m pip install -q --no-deps --no-build-isolation "${local_dists[@]}"
  "$target/bin/python" -m pip check >/dev/null \
    || { "$target/bin/python" -m pip check >&2; say "the lock is inconsistent: refresh it (./run.sh lock)"; exit 1; }
}

setup() {
  debian_packages
  check_python
  local stamp
  stamp=$(cat "$lock" pyproject.toml plugins/*/pyproject.toml implants/*/pyproject.toml | sha256sum | cut -c1-16)
  if [ "$(cat "$venv/.vsurgery-setup" 2>/dev/null)" != "$stamp" ]; then
    say "installing the locked packages, vsurgery and its plugin distributions into $venv"
    venv_from_lock "$venv" "$lock"
    echo "$stamp" > "$venv/.vsurgery-setup"
  fi
}

# study_workers [ARGS]: how many of a study's runs to compute side by side: one per core,
# no more than the memory holds (a run at the demo resolution peaked at 4.1 GiB; 16 GiB is
# the issue's bound for one at --full).
study_workers() {
  local per_run=6 cores memory
  case " $* " in *" --full "*) per_run=16 ;; esac
  cores=$(nproc 2>/dev/null || echo 1)
  memory=$(awk '/^MemTotal:/ {print int($2 / 1048576)}' /proc/meminfo 2>/dev/null || echo 0)
  local fit=$((memory / per_run))
  local n=$((cores < fit ? cores : fit))
  echo $((n < 1 ? 1 : n))
}

# compile_newest OUT: the newest releases that satisfy requirements.in, pinned with hashes.
compile_newest() {
  local out=$1 tools="$here/.venv-tools"
  if [ ! -x "$tools/bin/pip-compile" ]; then
    "$python" -m venv "$tools"
    "$tools/bin/python" -m pip install -q 'pip-tools>=7.4,<8'
  fi
  say "resolving the newest releases (pip-compile; a few minutes)"
  "$tools/bin/pip-compile" --quiet --upgrade --generate-hashes --allow-unsafe --strip-extras \
    --no-emit-index-url --no-emit-find-links --no-header --annotation-style line \
    --output-file "$out" requirements.in 2>/dev/null
  # The editable lines name this clone's folders by absolute path: set-up installs them
  # from the clone itself.
  sed -i -e '/^-e /d' -e '/^# WARNING: pip install will require/d' -e '/^# Consider using a hashable URL/d' "$out"
}

# versions FILE: "name==version" lines of a lock.
versions() { grep -oE '^[a-z0-9][a-z0-9._-]*==[^ ;\\]+' "$1" | sort; }

# suite_on_newest: the suite in a scratch venv of the newest releases; its lock in
# requirements.lock.new. Returns the suite's status.
suite_on_newest() {
  local scratch="$here/.venv-newest"
  compile_newest "$lock.new"
  venv_from_lock "$scratch" "$lock.new"
  local changes
  changes=$(diff <(versions "$lock") <(versions "$lock.new") | sed -n 's/^</  locked:/p; s/^>/  newest:/p' || true)
  say "what the newest releases change from requirements.lock:${changes:+$'\n'}${changes:-  nothing}"
  local status=0
  "$scratch/bin/python" -m pytest "$@" || status=$?
  return $status
}

job=${1:-}
[ $# -gt 0 ] && shift
case "$job" in
  study)
    setup
    out=${1:-out/study}
    [ $# -gt 0 ] && shift
    # The reference study on the shipped wrist: the healthy wrist and both four-corner
    # constructs under max grip and push-up, with the +-10% cancellous sensitivity, at the
    # demo resolution (--full: the study's h = 1.8 mm); runs already done are cached. Its
    # runs go side by side on the machine's cores (a solve uses one), unless the caller
    # says where (--workers N, --scheduler ADDRESS).
    where=(--workers "$(study_workers "$@")")
    case " $* " in *" --workers"* | *" --scheduler"*) where=() ;; esac
    "$venv/bin/vsurgery" run fca --out "$out" "${where[@]}" "$@"
    ;;
  test)
    debian_packages chromium
    setup
    exec "$venv/bin/python" -m pytest "$@"
    ;;
  lock)
    debian_packages
    check_python
    if suite_on_newest -q; then
      mv "$lock.new" "$lock"
      say "the suite passed on the newest releases: requirements.lock refreshed; commit it"
    else
      say "the suite failed on the newest releases: requirements.lock kept; the candidate is $lock.new"
      exit 1
    fi
    ;;
  latest)
    debian_packages
    check_python
    status=0
    suite_on_newest "$@" || status=$?
    rm -f "$lock.new"
    exit $status
    ;;
  *)
    sed -n '2,15s/^# \{0,1\}//p' "$0"
    exit 2
    ;;
esac
