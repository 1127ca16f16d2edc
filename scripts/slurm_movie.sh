#!/bin/sh
# Renders an animated scene as a Slurm array job and assembles its movie: TASKS array tasks
# each render one slice of the frames (`render --frames A..B`), then a job that starts only
# when all of them have succeeded (`--dependency=afterok`) runs `render movie`.
#
#   sh scripts/slurm_movie.sh SCENE.toml FRAMES.png MOVIE [TASKS]
#
#   SCENE.toml  an animated scene ([animation] frames, dt, fps)
#   FRAMES.png  the frames' name: FRAMES_0000.png, FRAMES_0001.png, ... (its directory is
#               created; it must be on a file system every node sees)
#   MOVIE       .gif, .apng, or .mp4 (ffmpeg on the assembling node's PATH)
#   TASKS       array tasks [4]; task i renders frames i*n/TASKS to (i+1)*n/TASKS - 1
#
# Run from the repository root after `cargo build --release -p renderer --bin render` (or set
# RENDER to the binary). Settings from the environment: RENDER [target/release/render],
# SBATCH_OPTIONS (more `sbatch` options for both jobs, e.g. "--partition=short --time=1:00:00"),
# CPUS [16] (cores per task: the render uses all it is given). Each task also writes its
# summary, FRAMES_summary_TASK.json, and its log, FRAMES_task_TASK.log, beside the frames.
# Each frame is written atomically as soon as it is done, so a task that is cancelled or fails
# can be rerun with its own --frames and the finished frames of the others are kept.
set -eu

if [ $# -lt 3 ]; then
    sed -n '2,21p' "$0" >&2
    exit 1
fi
scene=$1
frames=$2
movie=$3
tasks=${4:-4}
render=${RENDER:-target/release/render}
cpus=${CPUS:-16}
options=${SBATCH_OPTIONS:-}

# The frame count: the `frames = N` line of the scene's [animation] table.
count=$(awk '/^\[/ { section = $0 } section == "[animation]" && $1 == "frames" { print $3; exit }' "$scene")
if [ -z "$count" ]; then
    echo "$scene: no [animation] frames = N" >&2
    exit 1
fi
if [ "$tasks" -gt "$count" ]; then
    tasks=$count
fi
mkdir -p "$(dirname "$frames")"
base=${frames%.*}

# One array task: frames from TASK * count / tasks to (TASK + 1) * count / tasks - 1.
# shellcheck disable=SC2086
array=$(sbatch --parsable $options --array=0-$((tasks - 1)) --cpus-per-task="$cpus" \
    --job-name=render-frames --output="${base}_task_%a.log" --wrap "
        a=\$((SLURM_ARRAY_TASK_ID * $count / $tasks))
        b=\$(((SLURM_ARRAY_TASK_ID + 1) * $count / $tasks))
        '$render' '$scene' -o '$frames' --frames \$a..\$b --quiet \
            --summary '${base}_summary_'\$SLURM_ARRAY_TASK_ID.json")
echo "submitted $tasks frame tasks: job $array"

# shellcheck disable=SC2086
assemble=$(sbatch --parsable $options --dependency="afterok:$array" --cpus-per-task=1 \
    --job-name=render-movie --output="${base}_movie.log" \
    --wrap "'$render' movie '$scene' -o '$frames' --movie '$movie'")
echo "submitted the movie: job $assemble (after $array)"
