#!/usr/bin/env bash
# What would make the lab robot certifiable (results/robust_tune/README.md): the same synthesis
# (studies/lab_robot.toml) in the continuous-time limit (no sampling, exact state), and at 5 kHz
# with the velocity measured instead of differenced from the encoders.  From the project root:
#   BIPEDMC=build/bipedmc bash results/robust_tune/run_lab_limits.sh
set -euo pipefail
B=${BIPEDMC:-build/bipedmc}
out=results/robust_tune/lab
mkdir -p "$out"
run() { # name study
  local start end status
  start=$(date +%s.%N)
  set +e
  "$B" synthesize "$2" --out "$out/$1_synthesis.h5" --write-study "$out/$1_synthesized.toml" --force --threads 2 \
    > "$out/$1.txt" 2> "$out/$1.progress"
  status=$?
  set -e
  end=$(date +%s.%N)
  echo "exit $status, wall $(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }') s on 2 threads" >> "$out/$1.txt"
}
# Continuous time: no control rate, so no encoders, no differenced velocity and no filter to vary.
sed '/^control_rate = /d; /^encoder_counts = /d; /^velocity = /d; /^velocity_filter = /d; s/^name = "lab_robot"/name = "lab_robot_continuous"/' \
  studies/lab_robot.toml > "$out/lab_robot_continuous.toml"
run lab_robot_continuous "$out/lab_robot_continuous.toml"
# 5 kHz with the encoders' angles but a measured (exact) velocity: no difference, no filter.
sed 's/^control_rate = 1000$/control_rate = 5000/; /^velocity = /d; /^velocity_filter = /d; s/^name = "lab_robot"/name = "lab_robot_5000hz_measured_velocity"/' \
  studies/lab_robot.toml > "$out/lab_robot_5000hz_measured_velocity.toml"
run lab_robot_5000hz_measured_velocity "$out/lab_robot_5000hz_measured_velocity.toml"
