# Slurm profile: snakemake --workflow-profile workflow/profiles/slurm
# Simulation jobs go to Slurm via sbatch; collection, plotting and the report run locally
# (localrule). Jobs inherit the environment (PATH with the venv, NUMBA_CACHE_DIR).
executor: slurm                           # submit jobs with snakemake-executor-plugin-slurm
jobs: 4                                   # at most four jobs queued or running in Slurm at once
local-cores: 2                            # cores for the local rules on the submitting machine (the two solver compilations at once)
default-resources:                        # resources of jobs whose rule sets none (rules set mem_mb, runtime)
  slurm_partition: debug                  #   site setting: the partition to submit to
  mem_mb: 1000                            #   memory per job [MB]
  runtime: 30                             #   wall-time limit per job [min]
slurm-status-command: squeue              # query job states with squeue (sacct fails without accounting)
slurm-init-seconds-before-status-checks: 5  # first status check 5 s after submission (default 40)
printshellcmds: true                      # echo the shell commands of shell rules
show-failed-logs: true                    # print the log of a failed job
keep-going: true                          # finish independent jobs after one fails
rerun-incomplete: true                    # redo jobs that were interrupted
rerun-triggers: [mtime, params, input, code]  # what makes an existing output out of date
latency-wait: 30                          # seconds to wait for outputs written on another node
