"""Build the Snakemake HTML report (every figure with its caption) as part of the run.

Runs ``snakemake --report`` on the same Snakefile with the effective config of this run,
writing to a temporary file that is renamed into place.
"""

import os
import subprocess
import sys
from pathlib import Path


def main(smk, log):
    import yaml

    out = Path(smk.output.html)
    out.parent.mkdir(parents=True, exist_ok=True)
    config_file = out.with_name(f".{out.stem}.config.yaml")
    tmp = out.with_name(f".{out.stem}.tmp.html")
    config_file.write_text(yaml.safe_dump(dict(smk.config), sort_keys=True))
    # the interpreter running this job, so the report is built in the same environment
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", smk.params.snakefile, "--configfile", str(config_file),
           "--report", str(tmp), "--nolock", "--workflow-profile", "none", "--cores", "1"]
    print("running:", " ".join(cmd), file=log, flush=True)
    try:
        subprocess.run(cmd, check=True, stdout=log, stderr=subprocess.STDOUT)
        os.replace(tmp, out)
    finally:
        for path in (config_file, tmp):
            if path.exists():
                path.unlink()


if __name__ == "__main__":
    from _joblog import run_job

    run_job(main, snakemake)  # noqa: F821 (injected by Snakemake)
