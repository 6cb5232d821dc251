# The local profile (this 2-core machine, or a laptop): snakemake uses it without being asked (profiles/default
# links here). `cache` switches on the versioned-artifact store for every rule marked `cache: True`.
cores: 2
cache: []
rerun-incomplete: true
printshellcmds: true
default-resources:
  mem_mb: 1000
  runtime: 10
