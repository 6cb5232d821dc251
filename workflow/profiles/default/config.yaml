# The local profile (this 2-core machine, or a laptop): snakemake uses it without being asked (profiles/default
# links here). `cache` switches on the versioned-artifact store for every rule marked `cache: True`.
cores: 2
cache: []
rerun-incomplete: true
# a restored version's link into the store gets a new mtime, so the jobs made from it look older than their input;
# Snakemake then compares the input's checksum with the one it recorded when each such job ran, for files up to this
# size (its default, 1 MB, leaves out the dataset and the tabulation): docs/provenance.md, "Switching back"
max-checksum-file-size: 256MB
printshellcmds: true
default-resources:
  mem_mb: 1000
  runtime: 10
