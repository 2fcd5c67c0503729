# Snakemake profile for one machine with one CUDA GPU:
#
#   snakemake --profile workflow/profiles/gpu --config scale=paper
#
# `runtime.device: auto` (config.yaml) already makes every job use CUDA when torch sees a GPU;
# this profile only keeps the GPU from being oversubscribed. Each job that touches the networks
# takes one slot of the global `cuda` resource, so at most `cuda` of them share the GPU at a
# time (single-environment RL updates at batch 256 leave a GPU far from saturated, so a few side
# by side raise throughput), while the CPU-only jobs (merges, figures) fill the other cores.
# On a small GPU lower it: --resources cuda=1. The executed notebooks under
# results/<scale>/logs/ say which device each job used.
cores: all
resources:
  - cuda=4
set-resources:
  train:
    cuda: 1
  sweep:
    cuda: 1
  cases:
    cuda: 1
rerun-incomplete: true
keep-going: true
printshellcmds: false
show-failed-logs: true
