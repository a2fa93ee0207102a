"""Shared test setup: make the repository root importable however pytest is launched."""
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


def _export_tiny_model(directory):
    """A tiny random model exported like the real one (for pipeline/CLI tests)."""
    import torch

    from training.export import export_model
    from training.model import ModelConfig, PrimitiveTransformer

    torch.manual_seed(0)
    cfg = ModelConfig(n_points=128, n_latents=16, max_primitives=16, width=32, depth=2, heads=4, fourier=2)
    model = PrimitiveTransformer(cfg)
    with torch.no_grad():
        model.head_eos.proj.bias.fill_(-1.0)
    export_model(model, str(directory))


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def tiny_weights(tmp_path_factory):
    """Directory holding a tiny exported model (model.npz + model.json)."""
    pytest.importorskip("torch")
    d = tmp_path_factory.mktemp("tiny_weights")
    _export_tiny_model(d)
    return d
