# Where trn reads and writes. Everything a run produces lives under output_dir (git-ignored);
# set TRN_OUTPUT_DIR or `paths.output_dir=...` to move it (e.g. to scratch on a cluster).
root_dir: ${trn.root:}
data_dir: ${paths.root_dir}/data
output_dir: ${oc.env:TRN_OUTPUT_DIR,${paths.root_dir}/outputs}
cache_dir: ${paths.output_dir}/cache
