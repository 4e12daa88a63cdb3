"""Where the torch learners keep their networks and compute their updates (`--device`).

The device is how a command executes its runs, as the machine is: it is recorded in each run's
repro.json and is not part of a run's spec or id. PVP and the imitation learners draw their
batch rows and target noise on a CPU generator, so on another device they draw the same
ones; their floats differ in the last bits, as on another CPU model, and in a closed loop
with a human such differences can grow into other trajectories. The default is the CPU.
"""

DEVICES = ("cpu", "cuda", "auto")
"""What `--device` accepts: `auto` is CUDA where torch sees a GPU, else the CPU."""


def resolve_device(name: str):
    """The torch device for `--device NAME`; BadInput for an unknown name or a missing GPU."""
    import torch  # not at import: the CLI starts without torch

    from benchsuite.errors import BadInput

    if name not in DEVICES:
        raise BadInput(f"--device: unknown device {name!r} (allowed: {', '.join(DEVICES)})")
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda" and not torch.cuda.is_available():
        raise BadInput("--device cuda: torch sees no CUDA device here (allowed: cpu, auto)")
    return torch.device(name)


def describe_device(device) -> dict:
    """What repro.json records of a resolved device: its type, and the GPU's name."""
    import torch

    gpu = torch.cuda.get_device_name(device) if device.type == "cuda" else None
    return {"device": device.type, "gpu": gpu}
