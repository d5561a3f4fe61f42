# Print the composed config's summary and the library versions; check the environment.
_target_: trn.tasks.info.run
_partial_: true
# Modules that must import (e.g. `task.require=[cv2,rasterio]`); a missing one fails the job.
require: []
# Fail unless CUDA is usable (a quick check on a GPU node before a long training job).
require_cuda: false
