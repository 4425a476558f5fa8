#!/bin/bash
# Predict a study's sessions with a Slurm array job of N tasks: task I predicts the sessions whose index in
# sessions.txt (from 0; comments and blank lines not counted) modulo N is I (docs/input-formats.md, "What
# ratbody predict writes, and how it runs many sessions").
#
#   ls /data/study/*/DANNCE/predict00/save_data_AVG.mat > sessions.txt
#   sbatch --array=0-15 examples/slurm/predict_array.sh sessions.txt model.safetensors predictions/ 16
#   sbatch --array=0-3 examples/slurm/predict_array.sh sessions.txt shipped predictions/ 4 my_map.json --frames 0:6000
#
# MODEL "shipped" uses the shipped pretrained model. Each session goes to predictions/<session>/ and appears
# there only when complete. A task that is killed
# (time limit, preemption) leaves only a predictions/<session>.partial/ folder: resubmitting the same array,
# or one task of it (sbatch --array=3 ... 16), skips what is complete and redoes the rest. N is given, not
# read from the array, so that a resubmitted task splits the list as the first submission did.
#
# It runs the command of the Snakemake workflow's sharded jobs (workflows/README.md, "shards: N"), so a list the
# workflow wrote (OUT/lists/sessions.txt: NAME<tab>PATH lines) and OUT/predictions give the same folders.
#SBATCH --job-name=ratbody-predict
#SBATCH --cpus-per-task=2
#SBATCH --mem=8G
#SBATCH --time=04:00:00
#SBATCH --output=ratbody-predict-%A_%a.log
set -euo pipefail

sessions=${1:?usage: predict_array.sh SESSIONS.txt MODEL|shipped OUT_DIR N [MAP [MORE PREDICT OPTIONS...]]}
model=${2:?model file from ratbody train, or shipped}
out=${3:?output folder}
shards=${4:?the number of tasks N (the array is 0..N-1)}
map=${5:-assets/maps/dannce_mouse22.json}
index=${SLURM_ARRAY_TASK_ID:?run as an array job: sbatch --array=0-$((shards - 1)) ...}
model_option=()
[ "$model" = shipped ] || model_option=(--model "$model")

# The same command runs without Slurm too: for I in $(seq 0 $((N - 1))); do ratbody predict ... --shard $I/N; done
exec ratbody predict --sessions "$sessions" --shard "$index/$shards" "${model_option[@]}" --map "$map" \
  --meshes "${@:6}" --out "$out"
