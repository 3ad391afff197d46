#!/usr/bin/env bash
# prism's validation against outside references (colour-science, tmm, the SCHOTT
# catalogue, analytic optics). Usage, from anywhere:
#
#     bash validation/run.sh
#
# Creates validation/.venv if missing and installs validation/requirements.txt into it
# (again only when that file changes), builds prism in release mode, runs every
# validation/check_*.py, prints one line per check with its measured error and tolerance,
# and closes with "N passed, M failed". Exit status 1 if any check failed.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(dirname "$here")"
venv="$here/.venv"
python="${PYTHON:-python3}"

if [ ! -x "$venv/bin/python" ]; then
    echo "creating $venv"
    if ! "$python" -m venv "$venv"; then
        # Debian ships venv's ensurepip separately (python3-venv): install it where we can.
        rm -rf "$venv"
        if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
            echo "installing Debian's python3-venv"
            apt-get install -y -qq python3-venv >/dev/null \
                || { apt-get update -qq && apt-get install -y -qq python3-venv >/dev/null; }
            "$python" -m venv "$venv"
        else
            echo "validation: '$python -m venv' failed: install Debian's python3-venv" >&2
            exit 1
        fi
    fi
fi
stamp="$venv/.requirements.sha256"
want="$(sha256sum "$here/requirements.txt" | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
    echo "installing validation/requirements.txt"
    PIP_DISABLE_PIP_VERSION_CHECK=1 "$venv/bin/python" -m pip install --quiet --no-input \
        --no-deps -r "$here/requirements.txt"
    echo "$want" >"$stamp"
fi

(cd "$root" && cargo build --release -q)

results="$(mktemp)"
trap 'rm -f "$results"' EXIT
export PRISM_VALIDATION_RESULTS="$results"
export PYTHONDONTWRITEBYTECODE=1
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"

crashed=0
for script in "$here"/check_*.py; do
    name="$(basename "$script")"
    echo "== $name"
    before="$(grep -c '"ok": false' "$results" || true)"
    status=0
    "$venv/bin/python" "$script" || status=$?
    after="$(grep -c '"ok": false' "$results" || true)"
    if [ "$status" -ne 0 ] && [ "$after" -eq "$before" ]; then
        # The script stopped before recording a failing check: count it as one.
        echo "FAIL  $name exited with status $status before finishing its checks"
        crashed=$((crashed + 1))
    fi
done

passed="$(grep -c '"ok": true' "$results" || true)"
failed="$(grep -c '"ok": false' "$results" || true)"
failed=$((failed + crashed))
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
