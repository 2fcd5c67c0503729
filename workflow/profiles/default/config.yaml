# The workflow profile Snakemake applies by itself (workflow/profiles/default), beside any
# --profile. A fresh clone gives every file the checkout's mtime in no order, so an input can look
# newer than the results made from it; with the committed metadata (docs/pipeline.md, "A run in
# parts") Snakemake then compares the input's checksum instead, for files up to this size: the
# cubes (up to about 12 MB at long) included.
max-checksum-file-size: 100000000
