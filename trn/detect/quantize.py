"""An int8 copy of a detector's network for CPU inference: post-training static quantization (PyTorch's FX
graph mode, the x86 engine: per-channel int8 weights, activations' ranges from a histogram over
calibration images; Krishnamoorthi 2018, "Quantizing deep convolutional networks for efficient inference").
The Monte Carlo's render + detect path spends most of each frame in the network; int8 runs it ~1.8x faster
on this machine's CPU (`python -m trn.bench frames`). It is a different detector from the float one, a
little: `task=quantize` measures how (detections kept, centre shift against the float network's) and a
Monte Carlo that uses it measures its errors along its own frames, as it does for any detector.

The calibrated network is saved beside the checkpoint (`detector_int8.pt`: its quantized state and the
checkpoint's sha256) and rebuilt from it on load -- the same graph, the saved scales -- so every process
that loads it runs the same int8 network."""

from __future__ import annotations

import copy
import warnings
from pathlib import Path

import torch

#: The file beside a checkpoint that holds its int8 network (`task=quantize` writes it).
INT8_FILE = "detector_int8.pt"
ENGINE = "x86"


def int8_path(checkpoint: str | Path) -> Path:
    return Path(checkpoint).with_name(INT8_FILE)


def engine_available() -> bool:
    return ENGINE in torch.backends.quantized.supported_engines


def _no_engine(what: str) -> str:
    return (f"{what} needs PyTorch's {ENGINE!r} quantized engine, which this build lacks (it has "
            f"{torch.backends.quantized.supported_engines}): use detector.precision=fp32")  # fmt: skip


def _prepared(net: torch.nn.Module, example: torch.Tensor):
    from torch.ao.quantization import get_default_qconfig_mapping
    from torch.ao.quantization.quantize_fx import prepare_fx

    net = copy.deepcopy(net).eval().to(memory_format=torch.contiguous_format)
    # smp's input-size check branches on the tensor's shape, which FX cannot trace; the frames are 256 px
    # (a multiple of the encoder's output stride), checked by the float network at load.
    net.check_input_shape = lambda x: None
    torch.backends.quantized.engine = ENGINE
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # torch.ao's deprecation notices
        return prepare_fx(net, get_default_qconfig_mapping(ENGINE), example_inputs=(example,))


def _converted(prepared) -> torch.nn.Module:
    from torch.ao.quantization.quantize_fx import convert_fx

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return convert_fx(prepared).eval()


@torch.no_grad()
def quantize_int8(net: torch.nn.Module, calibration: torch.Tensor, batch_size: int = 8) -> torch.nn.Module:
    """The int8 network of `net`, its activation ranges observed over `calibration` (N, C, H, W), as the
    float network's input."""
    if not engine_available():
        raise RuntimeError(_no_engine("int8 inference"))
    prepared = _prepared(net, calibration[:2])
    for start in range(0, len(calibration), batch_size):
        prepared(calibration[start : start + batch_size])
    return _converted(prepared)


def save_int8(qnet: torch.nn.Module, checkpoint: str | Path, path: str | Path | None = None) -> Path:
    from trn.atomic import atomic_write
    from trn.data.cache import file_digest

    path = Path(path) if path is not None else int8_path(checkpoint)
    with atomic_write(path) as tmp:
        torch.save({"state_dict": qnet.state_dict(), "checkpoint_sha256": file_digest(Path(checkpoint)),
                    "engine": ENGINE}, tmp)  # fmt: skip
    return path


def load_int8(net: torch.nn.Module, checkpoint: str | Path, path: str | Path | None = None) -> torch.nn.Module:
    """The int8 network saved for `checkpoint` (its float network `net`), refused by name when absent, damaged
    or made from another checkpoint."""
    from trn.data.cache import file_digest

    path = Path(path) if path is not None else int8_path(checkpoint)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no int8 network for {checkpoint} (detector.precision=int8); make it with "
                                f"`python -m trn.run task=quantize detector.checkpoint={checkpoint}`, or use "
                                f"detector.precision=fp32")  # fmt: skip
    if not engine_available():
        raise RuntimeError(_no_engine(f"{path}: int8 inference"))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # quantized tensors' and TypedStorage's deprecation notices
            saved = torch.load(path, map_location="cpu", weights_only=True)
        state, digest = saved["state_dict"], saved["checkpoint_sha256"]
    except Exception as exc:
        raise ValueError(f"{path}: not a readable int8 network ({type(exc).__name__}: {exc})") from exc
    if digest != file_digest(Path(checkpoint)):
        raise ValueError(f"{path}: made from another checkpoint than {checkpoint} (sha256 differs); remake it with "
                         f"`python -m trn.run task=quantize detector.checkpoint={checkpoint}`")  # fmt: skip
    example = torch.zeros(2, 3, 256, 256)
    qnet = _converted(_prepared(net, example))  # the graph; the scales and weights come from the file
    try:
        qnet.load_state_dict(state)
    except (RuntimeError, KeyError) as exc:
        raise ValueError(f"{path}: does not fit the network of {checkpoint}: {exc}") from exc
    # U-Net++'s decoder concatenates feature maps quantized with scales of their own; the quantized cat
    # requantizes them to one and torch says so on every call (hundreds of lines in a Monte Carlo's log). The
    # accuracy it costs is measured against the float network (task=quantize, experiments/quantize).
    warnings.filterwarnings("ignore", message="All inputs of this cat operator must share the same quantization")
    return qnet
