#!/bin/bash
# research/queue.sh FILE: run the commands of FILE (one a line), 2 at a time, each logging to logs/<first word after train_lh.py>.log
cd /work/research-wt && . .venv/bin/activate
grep -v '^\s*#' "$1" | grep -v '^\s*$' | xargs -P 2 -I{} bash -c '{}'
