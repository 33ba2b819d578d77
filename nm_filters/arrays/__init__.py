"""Every node, topology, patch and sensor filter on plain vertex and face arrays.

``nm_filters.arrays.<name>(vertices, faces, **params)`` is the filter ``<name>`` without a
MeshSet: the same parameters, defaults, units, checks and seed semantics, and the same code
(each filter is written once against a target, :mod:`nm_filters.filters._targets`). It takes two
arrays, or any object with ``.vertices`` and ``.faces`` (a ``trimesh.Trimesh``, for one),
and returns a :class:`Result`, which unpacks as ``vertices, faces, truth``:

* ``vertices`` (n', 3) float64 and ``faces`` (m', 3) int64: the corrupted mesh. A filter that
  only selects or classifies returns the input vertices and faces as they are (after the
  conversion to float64 / int64, which copies only when needed);
* ``truth``: the ground truth :func:`nm_filters.ground_truth` gives for the MeshSet filter
  (``clean_vertices``, ``displacement``, ``vertex_index``, ``face_index``,
  ``removed_vertices``, ``removed_faces``, and ``cluster_centers`` or ``nvt_class`` /
  ``nvt_eigenvalues`` where the filter makes them), plus ``vertex_selection`` and
  ``face_selection`` for the filters that select: each field is computed when first read,
  from the input arrays (do not change them before).

``normals=`` (n, 3) gives the vertex normals to use (else the normalised sum of the unit
face normals, as the MeshSet filters compute them); ``selection=`` (n,) bool stands for the
current vertex selection (``selected_only``; none selected when omitted). Same input and
seed give the MeshSet filter's result: the same faces, positions within a few units in the
last place (the normals and ℓ are summed in another order, by compiled loops).

The input is never changed; float32 and non-contiguous arrays are accepted. Parameters are
checked first (``ParameterError``), then the mesh (``MeshError``: shapes, indices, NaN,
faces where needed), before any work.

Examples
--------
>>> import numpy as np, nm_filters.arrays as na
>>> vertices, faces = na.icosphere(2)
>>> noisy, faces_out, truth = na.apply_coord_noise_gaussian(vertices, faces, sigma=0.1, seed=0)
>>> bool(np.allclose(noisy - truth["displacement"], vertices)), faces_out is faces
(True, True)
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Mapping

import numpy as np

from ..errors import MeshError, ParameterError
from ..meshset import check_coordinates
from ..randomness import child_seed
from ..records import ground_truth_fields
from ..registry import FilterSpec, implementation_call, specs
from ..severity import level_parameters
from ._target import ArrayTarget

__all__ = ["CATEGORIES", "Result", "Truth", "corrupt", "icosphere", "filter_names", "sample_seed"]

#: the filter categories that have an array version
CATEGORIES = ("node", "topology", "patch", "sensor")


#: the fields of every ground truth (:func:`nm_filters.records.ground_truth_fields`)
_COMMON_FIELDS = ("vertex_index", "clean_vertices", "displacement", "face_index", "removed_vertices",
                  "removed_faces")


def _itself(value):
    return value


class Truth(Mapping):
    """The ground truth of a :class:`Result`: a read-only mapping whose fields are computed
    when first read (and kept)."""

    def __init__(self, makers: dict):
        self._makers, self._values = makers, {}

    def __getitem__(self, key):
        if key not in self._values:
            self._values[key] = self._makers[key]()
        return self._values[key]

    def __iter__(self):
        return iter(self._makers)

    def __len__(self):
        return len(self._makers)

    def __repr__(self):
        return f"Truth({', '.join(self._makers)})"


class Result:
    """What an array filter returns: ``vertices, faces, truth = result``.

    Attributes
    ----------
    vertices : (n', 3) float64 array
    faces : (m', 3) int64 array
    truth : Truth
        The ground truth (see the module), computed field by field when read.
    info : dict
        The facts the MeshSet filter records in its history (resolved unit length, ...).
    parameters : dict
        Every parameter as used, the resolved seed included.
    """

    __slots__ = ("vertices", "faces", "truth", "info", "parameters", "_target", "_common")

    def __init__(self, target: ArrayTarget, info: dict, parameters: dict):
        self.info, self.parameters = info, parameters
        self._target, self._common = target, None
        faces = target.faces()
        current = target.vertices if target.coordinates is None else target.coordinates
        if target.kept_vertices is None:
            self.vertices, self.faces = current, faces
        else:   # the survivors in their order, as pymeshlab compacts a mesh
            new_index = np.cumsum(target.kept_vertices) - 1
            self.vertices, self.faces = current[target.kept_vertices], new_index[faces[target.kept_faces]]
        makers = {key: functools.partial(self._common_field, key) for key in _COMMON_FIELDS}
        for key, value in target.extra.items():
            makers[key] = value.copy
        if target.face_attributes:
            from ..filters.patch import nvt_ground_truth
            for key, value in nvt_ground_truth(target.face_attributes.get).items():
                makers[key] = functools.partial(_itself, value)
        for element, mask in target.selections.items():
            makers[f"{element}_selection"] = functools.partial(np.array, mask, dtype=bool)
        self.truth = Truth(makers)

    def _common_field(self, key: str):
        """One of the fields every ground truth has (:func:`nm_filters.records.ground_truth_fields`),
        all made at the first read of one."""
        if self._common is None:
            target = self._target
            n, m = len(target.vertices), len(target.faces())
            if target.kept_vertices is None:
                vertex_index, face_index = np.arange(n, dtype=np.int64), np.arange(m, dtype=np.int64)
                clean = np.array(target.vertices)
            else:
                vertex_index, face_index = np.flatnonzero(target.kept_vertices), np.flatnonzero(target.kept_faces)
                clean = target.vertices[vertex_index]
            self._common = ground_truth_fields(self.vertices, clean, vertex_index, face_index, (n, m))
        return self._common[key]

    def __iter__(self):
        return iter((self.vertices, self.faces, self.truth))

    def __repr__(self):
        return f"Result(vertices={self.vertices.shape}, faces={self.faces.shape}, truth={self.truth!r})"


def _arrays(name: str, vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """``(vertices, faces)`` as float64 (n, 3) and int64 (m, 3) C-ordered arrays (copies only
    where the input is not so already), the vertices read-only; a mesh object's
    ``.vertices`` and ``.faces`` when ``faces`` is None."""
    if faces is None:
        if not (hasattr(vertices, "vertices") and hasattr(vertices, "faces")):
            raise MeshError(name, "give (vertices, faces) arrays, or one object with .vertices and "
                            f".faces (a trimesh.Trimesh); got {type(vertices).__name__} alone")
        vertices, faces = vertices.vertices, vertices.faces
    try:
        v = np.asarray(vertices)
        f = np.asarray(faces)
    except (TypeError, ValueError) as error:
        raise MeshError(name, f"the vertices and faces must be arrays: {error}") from None
    if v.ndim != 2 or v.shape[1] != 3 or v.dtype.kind not in "fiu":
        raise MeshError(name, f"vertices must be an (n, 3) array of numbers, got shape {v.shape} "
                        f"of {v.dtype}")
    if f.size == 0:
        f = np.empty((0, 3), dtype=np.int64)
    if f.ndim != 2 or f.shape[1] != 3 or f.dtype.kind not in "iu":
        raise MeshError(name, f"faces must be an (m, 3) array of vertex indices, got shape {f.shape} "
                        f"of {f.dtype}")
    # one pass: read as unsigned, a negative index is larger than any vertex count
    if len(f) and int(f.view(f.dtype.str.replace("i", "u")).max()) >= len(v):
        raise MeshError(name, f"faces refer to vertex {int(f.min() if f.min() < 0 else f.max())}; "
                        f"the mesh has {len(v)} vertices (0..{len(v) - 1})")
    v = np.ascontiguousarray(v, dtype=np.float64).view()
    v.flags.writeable = False
    return v, np.ascontiguousarray(f, dtype=np.int64)


def _per_vertex(name: str, what: str, value, n: int, dtype) -> np.ndarray | None:
    if value is None:
        return None
    array = np.asarray(value)
    shape = (n, 3) if what == "normals" else (n,)
    if array.shape != shape or (what == "selection" and array.dtype != bool):
        kind = "bool " if what == "selection" else ""
        raise ParameterError(name, f"expected a {kind}array of shape {shape}, got {array.dtype} "
                             f"of shape {array.shape}", what)
    if what == "normals" and not np.all(np.isfinite(array)):
        raise ParameterError(name, "the normals must be finite", what)
    return np.ascontiguousarray(array, dtype=dtype)


def run(spec: FilterSpec, vertices, faces=None, *, normals=None, selection=None, **params) -> Result:
    """Run the filter of ``spec`` on arrays (what every function of this module does)."""
    values = spec.resolve(params)
    v, f = _arrays(spec.name, vertices, faces)
    check_coordinates(spec.name, v, len(f), requires_faces=spec.requires_faces)
    target = ArrayTarget(v, f, _per_vertex(spec.name, "normals", normals, len(v), np.float64),
                         _per_vertex(spec.name, "selection", selection, len(v), bool))
    call = implementation_call(spec, values)
    info = spec.core(target, **call) or {}
    return Result(target, info, values)


def _array_function(spec: FilterSpec):
    def function(vertices, faces=None, /, *, normals=None, selection=None, **params):
        return run(spec, vertices, faces, normals=normals, selection=selection, **params)

    function.__name__ = function.__qualname__ = spec.name
    function.__module__ = __name__
    function.__signature__ = inspect.Signature(
        [inspect.Parameter("vertices", inspect.Parameter.POSITIONAL_ONLY),
         inspect.Parameter("faces", inspect.Parameter.POSITIONAL_ONLY, default=None),
         inspect.Parameter("normals", inspect.Parameter.KEYWORD_ONLY, default=None),
         inspect.Parameter("selection", inspect.Parameter.KEYWORD_ONLY, default=None)]
        + [inspect.Parameter(p.name, inspect.Parameter.KEYWORD_ONLY, default=p.default)
           for p in spec.params])
    params = "\n".join(p.numpydoc() for p in spec.params)
    example = ", seed=0" if spec.random else ""
    function.__doc__ = (
        f"{spec.summary}\n\nThe array version of :func:`nm_filters.{spec.name}` (see "
        f":mod:`nm_filters.arrays`).\n\nParameters\n----------\n"
        "vertices : (n, 3) array, or an object with .vertices and .faces\n"
        "faces : (m, 3) int array (omitted with a mesh object)\n"
        "normals : (n, 3) array, optional\n    Vertex normals to use instead of computed ones.\n"
        "selection : (n,) bool array, optional\n    The current vertex selection (default: none).\n"
        f"{params}\n\nReturns\n-------\nResult\n    ``vertices, faces, truth``.\n\n"
        f"Examples\n--------\n>>> import nm_filters.arrays as na\n"
        f">>> vertices, faces, truth = na.{spec.name}(*na.icosphere(2){example})\n")
    return function


def filter_names() -> list[str]:
    """The filters that have an array version, sorted (those of :data:`CATEGORIES`).

    Examples
    --------
    >>> "apply_coord_noise_gaussian" in filter_names()
    True
    """
    return [spec.name for spec in specs() if spec.category in CATEGORIES]


def corrupt(vertices, faces, name, level=None, *, seed: int | None = None, normals=None,
            selection=None) -> Result:
    """Apply the noise filter ``name`` at severity ``level`` 1..5, as
    :func:`nm_filters.corrupt` does on a MeshSet (same parameters, same result).

    ``corrupt(vertices, faces, name, level)``, or ``corrupt(mesh, name, level)`` with an
    object that has ``.vertices`` and ``.faces``.

    Examples
    --------
    >>> import nm_filters.arrays as na
    >>> vertices, faces, truth = na.corrupt(*na.icosphere(2), "meshing_remove_random_faces", 2, seed=0)
    >>> int(truth["removed_faces"].sum()) > 0
    True
    """
    if isinstance(faces, str):   # corrupt(mesh, name, level)
        faces, name, level = None, faces, name
    if name not in _FUNCTIONS:
        from ..registry import get_spec
        get_spec(name)   # an unknown name: UnknownFilterError with suggestions
        raise ParameterError(name, "this filter has no array version (categories: "
                             + ", ".join(CATEGORIES) + ")", "name")
    return _FUNCTIONS[name](vertices, faces, normals=normals, selection=selection,
                            **level_parameters(name, level, seed))


def sample_seed(seed: int, epoch: int, index: int) -> int:
    """The seed of sample ``index`` in epoch ``epoch`` of a training run seeded ``seed``.

    A data loader that corrupts each sample with this seed gives every sample of an epoch
    the same corruption whatever the number of workers and the order they take the samples
    in, and another one in the next epoch (docs/on_the_fly.md). The same in every process
    and on every machine (:func:`nm_filters.randomness.child_seed`).

    Examples
    --------
    >>> sample_seed(0, 1, 5) == sample_seed(0, 1, 5) != sample_seed(0, 2, 5)
    True
    """
    return child_seed(seed, "epoch", epoch, "sample", index)


def icosphere(subdivisions: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """A unit icosphere as (vertices, faces) arrays, for examples and tests: 12 vertices
    subdivided ``subdivisions`` times (each time every triangle into four).

    Examples
    --------
    >>> vertices, faces = icosphere(1)
    >>> vertices.shape, faces.shape
    ((42, 3), (80, 3))
    """
    t = (1.0 + 5 ** 0.5) / 2
    vertices = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]],
                        dtype=np.float64)
    faces = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                      [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                      [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                      [8, 6, 7], [9, 8, 1]], dtype=np.int64)
    for _ in range(subdivisions):
        edges = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
        unique, inverse = np.unique(edges, axis=0, return_inverse=True)
        mid = len(vertices) + inverse.reshape(3, -1).T          # midpoints of sides 01, 12, 20
        vertices = np.vstack([vertices, vertices[unique].mean(axis=1)])
        a, b, c = faces.T
        ab, bc, ca = mid.T
        faces = np.concatenate([np.stack(x, axis=1) for x in
                                ((a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca))])
    return vertices / np.linalg.norm(vertices, axis=1)[:, None], faces


_FUNCTIONS = {spec.name: _array_function(spec) for spec in specs() if spec.category in CATEGORIES}
globals().update(_FUNCTIONS)
__all__ += sorted(_FUNCTIONS)
