#!/bin/bash
# research/lanes.sh FILE: launch FILE's commands (one a line) in order, whenever fewer than 2 research jobs run.
cd /work/research-wt && . .venv/bin/activate
grep -v '^\s*#' "$1" | grep -v '^\s*$' | while read -r cmd; do
  while [ "$(pgrep -fc '^python research/(train_lh|eval_model)')" -ge 2 ]; do sleep 10; done
  echo "$(date +%T) start: $cmd"
  nohup bash -c "$cmd" >/dev/null 2>&1 &
  sleep 15
done
wait
