# Snakemake profile for a Slurm cluster (snakemake-executor-plugin-slurm, a project dependency):
#
#   snakemake --profile workflow/profiles/slurm --config scale=paper
#
# Run it on the login node, from the project root, in the project's virtual environment: every
# job is one `sbatch` (the environment is exported with --export=ALL, so the jobs find the same
# python, papermill and kernel) and the results land in the shared results/paper/. The rules name
# no cluster; everything cluster-specific is here or on the command line. Typical additions:
#   --default-resources slurm_account=ACCOUNT slurm_partition=PARTITION   (or see below)
#   --slurm-no-account                     (clusters without accounts)
#   --slurm-status-command squeue          (clusters without slurmdbd; needs MinJobAge >= 120 s)
# The resources below are sized for the paper scale (PROTOCOL budgets, paper network sizes,
# replay buffers of 1e6 transitions); smaller scales simply finish early.
executor: slurm
jobs: 250                      # Slurm jobs queued or running at once
max-jobs-per-timespan: 10/1s   # be kind to slurmctld
latency-wait: 60               # shared file systems can lag behind the job's end
rerun-incomplete: true
retries: 1                     # a failed job is submitted once more (common.smk: at least once, or --retries)
show-failed-logs: true         # print the failed job's log (the papermill text log)
keep-going: true               # one failed seed does not stop the other jobs
printshellcmds: false

default-resources:
  runtime: 30                  # minutes (sbatch -t)
  mem_mb: 2000
  cpus_per_task: 1             # the rules run single-threaded (threads: 1) by design
  # slurm_account: "my_account"
  # slurm_partition: "cpu"

set-resources:
  train:
    # 5 algorithms x 2 environments x 5 seeds, each up to 5000 episodes x 100 updates with the
    # paper's networks (2x1024 ensembles, 256-512-1024 hypernetwork trunks): one GPU and 24 h
    # each (an estimate, not yet measured on a GPU). A CPU-only cluster drops the GPU request,
    #   --set-resources train:gpu=0 train:runtime=4320
    # but on one core a paper-scale HypEMBER seed needs about 75 h (KS) and 375 h (gyre) of
    # updates (docs/performance.md). A job stopped at its time limit resumes from its checkpoint when
    # submitted again, so chain 72 h allocations with more retries: --retries 6.
    runtime: 1440              # 24 h
    mem_mb: 12000              # replay buffer (1e6 transitions, float32) + networks + optimiser
    cpus_per_task: 2           # environment stepping on the CPU beside the GPU updates
    gpu: 1                     # sbatch --gpus=1 (device: auto then picks CUDA)
    # gpu_model: "a100"        # sbatch --gpus=a100:1
    # slurm_partition: "gpu"
  sweep:
    runtime: 240               # 6 levels x selections x 20 episodes, batched
    mem_mb: 6000
  cases:
    runtime: 120
    mem_mb: 6000
  merge_training:
    runtime: 30
    mem_mb: 4000
  merge_robustness:
    runtime: 30
    mem_mb: 8000
  merge_cases:
    runtime: 30
    mem_mb: 4000
