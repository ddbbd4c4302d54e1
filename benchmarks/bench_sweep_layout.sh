#!/bin/bash
# Two one-thread runs at a time against one two-thread run, on the paper bed (granimpact bench).
cd "$(dirname "$0")/.."
B=".venv/bin/granimpact bench --preset paper --steps 4000 --json"
for rep in 1 2 3; do
  echo "rep $rep 2x1 $(date -Is) load $(cut -d' ' -f1 /proc/loadavg)"
  $B --threads 1 > ${TMPDIR:-/tmp}/b1a.json & $B --threads 1 > ${TMPDIR:-/tmp}/b1b.json; wait
  cat ${TMPDIR:-/tmp}/b1a.json ${TMPDIR:-/tmp}/b1b.json
  echo "rep $rep 1x2 $(date -Is) load $(cut -d' ' -f1 /proc/loadavg)"
  $B --threads 2
done
