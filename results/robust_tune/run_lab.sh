#!/usr/bin/env bash
# The lab robot (studies/lab_robot.toml) synthesised at 1, 2, 5 and 10 kHz: the certified gains or
# the stated infeasibility at each rate (1, 2, 5, 10 kHz) (results/robust_tune/README.md).  From the project root:
#   BIPEDMC=build/bipedmc bash results/robust_tune/run_lab.sh
set -euo pipefail
B=${BIPEDMC:-build/bipedmc}
out=results/robust_tune/lab
mkdir -p "$out"
for rate in 1000 2000 5000 10000; do
  study="$out/lab_robot_${rate}hz.toml"
  sed "s/^control_rate = 1000$/control_rate = $rate/; s/^name = \"lab_robot\"/name = \"lab_robot_${rate}hz\"/" \
    studies/lab_robot.toml > "$study"
  start=$(date +%s.%N)
  set +e
  "$B" synthesize "$study" --out "$out/lab_robot_${rate}hz_synthesis.h5" \
    --write-study "$out/lab_robot_${rate}hz_synthesized.toml" --force --threads 2 > "$out/lab_robot_${rate}hz.txt" 2> "$out/lab_robot_${rate}hz.progress"
  status=$?
  set -e
  end=$(date +%s.%N)
  echo "exit $status, wall $(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }') s on 2 threads" >> "$out/lab_robot_${rate}hz.txt"
done
