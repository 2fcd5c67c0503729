# Local runs: `snakemake --cores 2` picks this profile up via the Snakefile's workflow/profiles/default.
cores: 2
rerun-incomplete: true
printshellcmds: false
keep-going: false
show-failed-logs: true
