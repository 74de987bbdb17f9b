#!/bin/bash
# Stops what .ci/slurm-up.sh started.
for d in slurmd slurmctld munged; do pkill -x "$d" 2>/dev/null; done
sleep 1
for d in slurmd slurmctld munged; do pkill -9 -x "$d" 2>/dev/null; done
exit 0
