#!/bin/sh
# Run `PYTHON -m pip install ARGS...`, trying again after a pause when it fails.
# The headless Blenders (bpy) are wheels of some 370 MB; a connection that drops
# part-way through one should cost a retry, not the whole setup.
# Usage: tools/pip_install.sh PYTHON ARGS...   (IB_PIP_ATTEMPTS, default 4)
python="$1"
shift
attempts="${IB_PIP_ATTEMPTS:-4}"
# pip 25.1 and later resume an interrupted download instead of starting over.
resume=""
if "$python" -m pip install --help 2>/dev/null | grep -q -- '--resume-retries'; then
    resume="--resume-retries 20"
fi
attempt=1
while :; do
    # shellcheck disable=SC2086
    "$python" -m pip install $resume "$@" && exit 0
    if [ "$attempt" -ge "$attempts" ]; then
        echo "pip install failed $attempt times; giving up." >&2
        exit 1
    fi
    pause=$((attempt * 20))
    echo "pip install failed (attempt $attempt of $attempts); trying again in $pause s." >&2
    sleep "$pause"
    attempt=$((attempt + 1))
done
