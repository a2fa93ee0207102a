"""Several whole answers per input, the best-fitting one kept (pipeline.best_attempt)."""
import numpy as np
import pytest

from primitive_anything_addon.core import pipeline
from primitive_anything_addon.core.engine import load_model
from primitive_anything_addon.core.fit import score
from primitive_anything_addon.core.sampling import sample_mesh_surface
from primitive_anything_addon.core.tokenizer import decode

CUBE_V = np.array([[x, y, z] for x in (-0.8, 0.8) for y in (-0.5, 0.5) for z in (-0.3, 0.3)], float)
CUBE_F = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                   [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


@pytest.fixture(scope="module")
def model(tiny_weights):
    return load_model(str(tiny_weights))


@pytest.fixture(scope="module")
def cloud(model):
    points, normals = sample_mesh_surface(CUBE_V, CUBE_F, 1024, seed=0)
    return points, normals, pipeline.decoder_samples(points, model, 0)


def test_one_attempt_is_the_plain_answer(model, cloud):
    points, normals, sub = cloud
    settings = pipeline.Settings(attempts=1)
    tokens, _ = pipeline.best_attempt(model, points, normals, sub, settings)
    assert np.array_equal(tokens, model.generate(points[sub], normals[sub], settings.decode_options()))


def test_the_kept_answer_fits_best(model, cloud):
    points, normals, sub = cloud
    settings = pipeline.Settings(attempts=5)
    answers = [model.generate(points[sub], normals[sub], settings.decode_options(k)) for k in range(5)]
    assert len({a.tobytes() for a in answers}) > 1  # the sampled attempts really differ
    scores = [score(decode(a), points[: pipeline.SELECTION_POINTS]) for a in answers]
    tokens, assembly = pipeline.best_attempt(model, points, normals, sub, settings)
    assert np.array_equal(tokens, answers[int(np.argmin(scores))])
    assert len(assembly) == len(tokens)
    again, _ = pipeline.best_attempt(model, points, normals, sub, settings)
    assert np.array_equal(tokens, again)  # same seed, same answer


def test_attempt_options():
    s = pipeline.Settings(seed=7)
    first, later = s.decode_options(0), s.decode_options(2)
    assert first.temperature == 0 and first.seed == 7
    assert later.temperature == pipeline.ATTEMPT_TEMPERATURE and later.top_p == pipeline.ATTEMPT_TOP_P and later.seed == 9
    hot = pipeline.Settings(temperature=1.2, top_p=0.5).decode_options(3)
    assert hot.temperature == 1.2 and hot.top_p == 0.5  # the user's own sampling is kept


@pytest.mark.parametrize("value", [0, 17, 2.5, True])
def test_attempts_are_checked(value):
    with pytest.raises(pipeline.InputError, match="attempts"):
        pipeline.Settings(attempts=value).check()


def test_pipeline_uses_the_attempts(model):
    one = pipeline.abstract_mesh(CUBE_V, CUBE_F, pipeline.Settings(attempts=1, refine=False, symmetry=False, snap=False), model)
    four = pipeline.abstract_mesh(CUBE_V, CUBE_F, pipeline.Settings(attempts=4, refine=False, symmetry=False, snap=False), model)
    fit = lambda r: score(r.normalized, r.points[: pipeline.SELECTION_POINTS])
    assert fit(four) <= fit(one)
