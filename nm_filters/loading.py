"""Mesh files checked before pymeshlab parses them, and :func:`load`.

pymeshlab trusts what a file declares: a face index beyond the vertex count crashes the
interpreter (SIGSEGV), a PLY header declaring 10⁸ elements allocates gigabytes before
failing, NaN coordinates in an OBJ are dropped silently (the faces are renumbered, so the
mesh is another one), a directory makes it spin forever. :func:`check_mesh_file` reads
the file with vectorised numpy first and refuses, in one line naming the file, what would
crash or mislead pymeshlab:

* not a regular file (a directory, a device), empty, an extension pymeshlab does not read,
  binary bytes where text is expected;
* counts declared in PLY (ascii and binary) and OFF headers that the file's size cannot hold
  (a header bomb), binary STL whose triangle count does not match its size;
* face indices out of range (OBJ, OFF, PLY; in OBJ also 0, and negative indices reaching
  before the first vertex);
* NaN or infinite coordinates.

Where a check cannot be made cheaply (other formats, PLY/OFF layouts outside the common
ones), the file is first loaded in a child process, whose death becomes the same kind of
one-line error (:class:`MeshFileError`). After pymeshlab has loaded a file, :func:`load`
also compares the vertex count with the one the file declares and checks that every
coordinate is finite.

Examples
--------
>>> import tempfile, os
>>> path = os.path.join(tempfile.mkdtemp(), "bad.obj")
>>> _ = open(path, "w").write("v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nf 1 2 2147483647\\n")
>>> load(path)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
nm_filters.loading.MeshFileError: .../bad.obj: face index 2147483647 is out of range (...)
"""

from __future__ import annotations

import mmap
import os
import re
import stat
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import NMFilterError

__all__ = ["MeshFileError", "READABLE_SUFFIXES", "FileFacts", "check_mesh_file", "load"]

#: Extensions pymeshlab 2025.7 reads meshes from.
READABLE_SUFFIXES = frozenset({".obj", ".ply", ".off", ".stl", ".tri", ".asc", ".xyz", ".pts",
                               ".apts", ".txt", ".3ds", ".dae", ".wrl", ".x3d", ".x3dv", ".vmi",
                               ".ptx", ".glb", ".gltf", ".ctm", ".e57", ".fbx", ".pdb", ".qobj",
                               ".bre", ".3mf"})

_CHUNK = 1 << 23          # OBJ files are scanned in 8 MB pieces cut at line ends
_HEADER_LIMIT = 1 << 20   # a PLY header longer than this is refused
_PLY_SIZES = {"char": 1, "int8": 1, "uchar": 1, "uint8": 1, "short": 2, "int16": 2, "ushort": 2,
              "uint16": 2, "int": 4, "int32": 4, "uint": 4, "uint32": 4, "float": 4, "float32": 4,
              "double": 8, "float64": 8}
_PLY_DTYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
               "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
               "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


class MeshFileError(NMFilterError):
    """A mesh file that is refused before (or after) pymeshlab reads it; names the file.

    Examples
    --------
    >>> str(MeshFileError("in.obj", "the file is empty"))
    'in.obj: the file is empty'
    """


@dataclass
class FileFacts:
    """What :func:`check_mesh_file` learned: the format, the vertex count the file declares
    (None when unknown) and whether pymeshlab must first read it in a child process."""

    path: str
    format: str
    vertices: int | None = None
    faces: int | None = None
    isolate: bool = False


def check_mesh_file(path) -> FileFacts:
    """Check a mesh file before pymeshlab parses it; raise :class:`MeshFileError` if it would
    crash or mislead pymeshlab.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    FileFacts

    Raises
    ------
    FileNotFoundError
        If nothing exists at ``path``.
    MeshFileError
        For everything listed in the module's description.

    Examples
    --------
    >>> import pymeshlab, pathlib
    >>> bunny = pathlib.Path(pymeshlab.__file__).parent / "tests/sample_meshes/bunny.obj"
    >>> check_mesh_file(bunny).vertices
    28088
    """
    name = os.fspath(path)
    try:
        info = os.stat(name)
    except FileNotFoundError:
        raise FileNotFoundError(f"mesh file {name} not found") from None
    except OSError as error:
        raise MeshFileError(name, f"cannot be read ({error.strerror or error})") from None
    if stat.S_ISDIR(info.st_mode):
        raise MeshFileError(name, "is a directory, not a mesh file")
    if not stat.S_ISREG(info.st_mode):
        raise MeshFileError(name, "is not a regular file")
    suffix = Path(name).suffix.lower()
    if suffix not in READABLE_SUFFIXES:
        raise MeshFileError(name, f"the extension {suffix or '(none)'!r} is not a mesh format "
                            "pymeshlab reads (" + ", ".join(sorted(READABLE_SUFFIXES)) + ")")
    if info.st_size == 0:
        raise MeshFileError(name, "the file is empty")
    try:
        with open(name, "rb") as handle:   # mapped, not copied: pymeshlab reads the same pages next
            data = mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ)
    except OSError as error:
        raise MeshFileError(name, f"cannot be read ({error.strerror or error})") from None
    checker = {".obj": _check_obj, ".ply": _check_ply, ".off": _check_off, ".stl": _check_stl}.get(suffix)
    if checker is None:
        return FileFacts(name, suffix[1:], isolate=True)
    return checker(name, data)


# -- OBJ ---------------------------------------------------------------------------------
def _check_obj(name: str, data: bytes) -> FileFacts:
    _refuse_binary(name, data, "an OBJ file is text")
    vertices = faces = 0
    top = 0                         # the largest positive face index
    offset, size = 0, len(data)
    while offset < size:
        limit = min(offset + _CHUNK, size)
        end = size if limit == size else data.rfind(b"\n", offset, limit) + 1
        if end <= offset:            # a line longer than a chunk
            end = data.find(b"\n", limit) + 1 or size
        chunk = np.frombuffer(data, np.uint8, end - offset, offset)
        starts, stops, kind = _obj_lines(chunk)
        is_vertex = kind == ord("v")
        _refuse_obj_nonfinite(name, data, offset, chunk, starts, is_vertex)
        before = vertices + np.cumsum(is_vertex)   # vertices defined up to each line
        count, chunk_top = _check_obj_faces(name, data, offset, starts, stops, kind == ord("f"), before)
        faces, top = faces + count, max(top, chunk_top)
        vertices = int(before[-1]) if len(before) else vertices
        offset = end
    if vertices == 0:
        raise MeshFileError(name, "no vertex lines ('v x y z'): not an OBJ mesh")
    if top > vertices:
        raise MeshFileError(name, f"face index {top} is out of range (the file has {vertices} vertices)")
    return FileFacts(name, "obj", vertices, faces)


def _obj_lines(chunk: np.ndarray):
    """Line starts and ends of a chunk, and their keyword: 'v' or 'f' followed by a blank, else 0."""
    ends = np.flatnonzero(chunk == 10)
    starts = np.empty(len(ends) + 1, dtype=np.int64)
    starts[0], starts[1:] = 0, ends + 1
    stops = np.append(ends, len(chunk))
    if starts[-1] >= len(chunk):   # the chunk ends with a newline
        starts, stops = starts[:-1], stops[:-1]
    first, second = chunk[starts], chunk[np.minimum(starts + 1, len(chunk) - 1)]
    blank = (second == 32) | (second == 9)
    kind = np.where(blank & ((first == ord("v")) | (first == ord("f"))), first, 0)
    return starts, stops, kind


def _refuse_obj_nonfinite(name, data, offset, chunk, starts, is_vertex) -> None:
    """NaN and inf are the only spellings of a number with an 'n': refuse them in 'v' lines
    (the 'n' of a 'vn' keyword, one per normal line, is passed over first)."""
    letters = np.flatnonzero((chunk | 32) == ord("n"))
    letters = letters[chunk[letters - 1] != ord("v")]
    if not len(letters):
        return
    line = np.searchsorted(starts, letters, side="right") - 1
    bad = line[is_vertex[line]]
    if len(bad):
        start = offset + int(starts[bad[0]])
        raise MeshFileError(name, "a vertex has a NaN or infinite coordinate: "
                            + repr(_line_text(data[start:start + 80])))


def _check_obj_faces(name, data, offset, starts, stops, is_face, before) -> tuple[int, int]:
    """Check the vertex indices of the face lines of a chunk; returns their number and the
    largest positive index.

    Each run of consecutive face lines is read at once, in numpy: every blank-separated
    token after ``f`` starts with its vertex index (``v``, ``v/t``, ``v//n``, ``v/t/n``),
    whose digits are accumulated column by column.
    """
    rows = np.flatnonzero(is_face)
    top = 0
    if not len(rows):
        return 0, top
    breaks = np.flatnonzero(np.diff(rows) != 1)
    firsts, lasts = rows[np.r_[0, breaks + 1]], rows[np.r_[breaks, len(rows) - 1]]
    digits = len(str(len(data) // 8))   # a vertex line has at least 8 bytes: "v 0 0 0" and its end
    for first, last in zip(firsts.tolist(), lasts.tolist()):
        index = _obj_vertex_indices(name, data, offset + int(starts[first]), offset + int(stops[last]), digits)
        if not len(index):
            continue
        if np.any(index == 0):
            raise MeshFileError(name, "face index 0: OBJ indices start at 1")
        low, defined = int(index.min()), int(before[first])  # no vertex line inside the run
        if -low > defined:
            raise MeshFileError(name, f"face index {low} reaches before the first vertex "
                                f"({defined} vertices are defined before that face)")
        top = max(top, int(index.max()))
    return len(rows), top


def _obj_vertex_indices(name: str, data, start: int, stop: int, digits: int) -> np.ndarray:
    """The vertex index of every token of a run of face lines, ``data[start:stop]``; an
    index of more than ``digits`` digits is refused.

    The run is read in place, with the ``digits + 2`` bytes after it (a run ends at a line
    end; a padded copy only where the file ends sooner). A token starts after a space or a
    tab (the keyword ``f`` starts its line); its leading digits are read column by column,
    one gathered byte per token, for as long as some token still has digits (Horner's rule
    gives the values on the way).
    """
    size = stop - start
    if stop + digits + 2 <= len(data):
        raw = np.frombuffer(data, np.uint8, size + digits + 2, start)
    else:
        raw = np.frombuffer(bytes(data[start:stop]) + b"\n" * (digits + 2), np.uint8)
    text = raw[:size]
    spaced = np.flatnonzero((text == 32) | (text == 9))
    begins = spaced[raw[spaced + 1] > 32] + 1
    negative = raw[begins] == ord("-")
    at = begins + negative
    kind = np.int32 if digits <= 9 else np.int64   # 32 bits hold 9 digits, and go faster
    value = np.zeros(len(at), dtype=kind)
    length = np.zeros(len(at), dtype=np.int64)
    alive = np.ones(len(at), dtype=bool)
    position = at.copy()
    for column in range(digits + 1):
        digit = (raw[position] - np.uint8(48)).astype(kind)   # digits become 0..9, others wrap above 9
        alive &= digit < 10
        if column == 0 and not alive.all():
            _refuse_token(name, text, int(begins[np.argmin(alive)]), "something other than vertex indices")
        if not alive.any():
            break
        if column == digits:   # longer than any index the file can hold
            bad = int(at[np.argmax(alive)])
            token = raw[bad:bad + 40].tobytes().split(None, 1)[0].split(b"/", 1)[0].decode("ascii", "replace")
            raise MeshFileError(name, f"face index {token} is out of range (the file is too "
                                "small to hold that many vertices)")
        value = np.where(alive, value * kind(10) + digit, value)   # a dead token's product is dropped
        length += alive
        position += 1
    after = raw[at + length]
    wrong = (after > 32) & (after != ord("/"))
    if np.any(wrong):
        _refuse_token(name, text, int(at[np.argmax(wrong)]), "a malformed vertex index")
    value = value.astype(np.int64)
    return np.where(negative, -value, value)


def _refuse_token(name: str, raw: np.ndarray, at: int, what: str):
    text = raw.tobytes()
    raise MeshFileError(name, f"a face line holds {what}: "
                        + repr(_line_text(text[text.rfind(b"\n", 0, at) + 1:])))


def _line_text(text: bytes) -> str:
    return text[:80].split(b"\n", 1)[0].decode("ascii", "replace").strip()


def _refuse_binary(name: str, data: bytes, what: str) -> None:
    if b"\0" in data[:65536]:
        raise MeshFileError(name, f"holds binary bytes ({what}): a corrupt or mislabelled file")


# -- PLY ---------------------------------------------------------------------------------
@dataclass
class _Element:
    name: str
    count: int
    props: list          # (name, type) or (name, count type, item type) for lists


def _ply_header(name: str, data: bytes):
    if data[:3] != b"ply":
        raise MeshFileError(name, "does not start with 'ply': not a PLY file")
    match = re.search(rb"end_header[ \t]*\r?\n", data[:_HEADER_LIMIT])
    if not match:
        raise MeshFileError(name, "has no 'end_header' line in its first MB: a corrupt PLY header")
    lines = data[:match.start()].decode("ascii", "replace").splitlines()[1:]
    fmt, elements = None, []
    for line in lines:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        if words[0] == "format" and len(words) >= 2:
            fmt = words[1]
        elif words[0] == "element" and len(words) == 3:
            try:
                count = int(words[2])
            except ValueError:
                count = -1
            if count < 0:
                raise MeshFileError(name, f"the PLY header declares {words[2]!r} {words[1]} elements")
            elements.append(_Element(words[1], count, []))
        elif words[0] == "property" and elements:
            if len(words) == 5 and words[1] == "list" and words[2] in _PLY_SIZES and words[3] in _PLY_SIZES:
                elements[-1].props.append((words[4], words[2], words[3]))
            elif len(words) == 3 and words[1] in _PLY_SIZES:
                elements[-1].props.append((words[2], words[1]))
            else:
                raise MeshFileError(name, f"the PLY header has an unreadable property line {line!r}")
        else:
            raise MeshFileError(name, f"the PLY header has an unreadable line {line!r}")
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise MeshFileError(name, f"the PLY format {fmt!r} is not ascii or binary")
    return fmt, elements, match.end()


def _check_ply(name: str, data: bytes) -> FileFacts:
    fmt, elements, body = _ply_header(name, data)
    counts = {e.name: e.count for e in elements}
    vertices, faces = counts.get("vertex", 0), counts.get("face")
    declared = ", ".join(f"{e.count} {e.name}" for e in elements)
    available = len(data) - body
    if fmt == "ascii":
        least = sum(e.count * 2 * max(len(e.props), 1) for e in elements)   # "0 " per value
    else:
        least = sum(e.count * sum(_PLY_SIZES[p[1]] for p in e.props) for e in elements)
    if least > available:
        raise MeshFileError(name, f"the PLY header declares {declared} elements (at least {least} "
                            f"bytes) but the file holds {available} bytes after its header")
    facts = FileFacts(name, "ply", vertices, faces)
    if fmt == "ascii":
        facts.isolate = not _check_ply_ascii(name, data, body, elements)
    else:
        facts.isolate = not _check_ply_binary(name, data, body, elements, fmt)
    return facts


def _check_ply_binary(name, data, body, elements, fmt) -> bool:
    """Check the common binary layout (fixed-size elements, triangle or quad faces) exactly;
    False when the file has another layout (then it is loaded in a child process)."""
    order = "<" if fmt == "binary_little_endian" else ">"
    for corners in (3, 4):
        offset, arrays = body, {}
        for element in elements:
            fields = []
            for prop in element.props:
                if len(prop) == 3:
                    fields += [(prop[0] + "#n", order + _PLY_DTYPES[prop[1]]),
                               (prop[0], order + _PLY_DTYPES[prop[2]], (corners,))]
                else:
                    fields.append((prop[0], order + _PLY_DTYPES[prop[1]]))
            dtype = np.dtype(fields)
            if offset + dtype.itemsize * element.count > len(data):
                break
            arrays[element.name] = np.frombuffer(data, dtype, element.count, offset)
            offset += dtype.itemsize * element.count
        else:
            if offset == len(data) and _ply_lists_have(arrays, elements, corners):
                _check_ply_arrays(name, arrays, elements)
                return True
        if not any(len(p) == 3 for e in elements for p in e.props):
            break
    return False


def _ply_lists_have(arrays, elements, corners) -> bool:
    return all(np.all(arrays[e.name][p[0] + "#n"] == corners)
               for e in elements for p in e.props if len(p) == 3)


def _check_ply_arrays(name, arrays, elements) -> None:
    vertex = arrays.get("vertex")
    count = 0 if vertex is None else len(vertex)
    if vertex is not None:
        for axis in ("x", "y", "z"):
            if axis in vertex.dtype.names and not np.all(np.isfinite(vertex[axis])):
                raise MeshFileError(name, f"a vertex has a NaN or infinite {axis} coordinate")
    face = arrays.get("face")
    if face is not None:
        for field in ("vertex_indices", "vertex_index"):
            if field in face.dtype.names and len(face):
                _refuse_indices(name, face[field], count)


def _refuse_indices(name: str, index: np.ndarray, count: int) -> None:
    if not len(index):
        return
    top, low = index.max(), index.min()
    if top >= count or low < 0:
        bad = top if top >= count else low
        raise MeshFileError(name, f"face index {int(bad)} is out of range (the file has {count} vertices)")


def _check_ply_ascii(name, data, body, elements) -> bool:
    """Check an ascii PLY: every row present, finite coordinates, face indices in range.
    False for a layout this check does not read (then it is loaded in a child process)."""
    _refuse_binary(name, data[body: body + 65536], "the PLY header says ascii")
    rows = sum(e.count for e in elements)
    text = np.frombuffer(data, np.uint8, len(data) - body, body)
    ends = np.flatnonzero(text == 10)
    lines = len(ends) + bool(len(text) and text[-1] != 10)
    if lines < rows:
        raise MeshFileError(name, f"the PLY header declares {rows} rows but the file has "
                            f"{lines} lines after its header")
    ends = np.append(ends, len(text))
    first, vertices = 0, 0
    for element in elements:
        if not element.count:
            continue
        start = int(ends[first - 1]) + 1 if first else 0
        block = data[body + start: body + int(ends[first + element.count - 1])]
        first += element.count
        if element.name == "vertex":
            vertices = element.count
            if any(len(p) == 3 for p in element.props):
                return False
            _refuse_text_nonfinite(name, block)
        elif element.name == "face":
            if len(element.props) != 1 or len(element.props[0]) != 3:
                return False
            index = _list_rows(name, block, element.count)
            if index is None:
                return False
            _refuse_indices(name, index, vertices)
    return True


def _refuse_text_nonfinite(name: str, block: bytes) -> None:
    """NaN and inf are the only spellings of a number with an 'n'."""
    if np.any((np.frombuffer(block, np.uint8) | 32) == ord("n")):
        raise MeshFileError(name, "a vertex has a NaN or infinite coordinate")


def _list_rows(name: str, block: bytes, rows: int) -> np.ndarray | None:
    """The items of ``rows`` text lines ``k i1 .. ik [more numbers]`` (PLY and OFF faces), or
    None when the lines hold something other than whole numbers."""
    try:
        values = np.fromstring(block, dtype=np.int64, sep=" ")
    except ValueError:
        return None
    for k in (3, 4):    # triangles or quads only: one reshape
        if values.size == (k + 1) * rows and np.all(values[::k + 1] == k):
            return values.reshape(rows, k + 1)[:, 1:]
    raw = np.frombuffer(block + b"\n", np.uint8)
    blank = raw <= 32
    starts = np.flatnonzero(~blank & np.r_[True, blank[:-1]])
    ends = np.flatnonzero(raw == 10)[:rows]
    lengths = np.diff(np.r_[0, np.searchsorted(starts, ends)])
    if lengths.sum() != values.size:
        return None
    offsets = np.r_[0, np.cumsum(lengths)[:-1]]
    k = values[offsets]
    if np.any(k < 0) or np.any(k + 1 > lengths):
        raise MeshFileError(name, "a face row's vertex count does not match its indices")
    position = np.repeat(offsets + 1, k) + np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)
    return values[position]


# -- OFF ---------------------------------------------------------------------------------
_OFF_HEAD = re.compile(rb"\A(?:[ \t]*(?:#[^\n]*)?\r?\n)*[ \t]*(ST)?(C)?(N)?(4)?(n)?OFF\b")


def _check_off(name: str, data: bytes) -> FileFacts:
    head = _OFF_HEAD.match(data[:4096])
    if not head:
        raise MeshFileError(name, "does not start with 'OFF': not an OFF file")
    rest = data[head.end(): head.end() + 65536]
    if rest.lstrip(b" \t").startswith(b"BINARY"):
        return FileFacts(name, "off", isolate=True)
    _refuse_binary(name, data, "an OFF file is text")
    match = re.match(rb"(?:\s|#[^\n]*\n)*?\s*(\d+)\s+(\d+)(?:[ \t]+(\d+))?[ \t]*\r?\n", rest)
    if not match:
        raise MeshFileError(name, "has no 'vertices faces edges' counts after 'OFF'")
    vertices, faces = int(match.group(1)), int(match.group(2))
    body = head.end() + match.end()
    available = len(data) - body
    least = vertices * 6 + faces * 8   # "0 0 0\n" and "3 0 1 2\n"
    if least > available:
        raise MeshFileError(name, f"declares {vertices} vertices and {faces} faces (at least {least} "
                            f"bytes) but the file holds {available} bytes after its counts")
    facts = FileFacts(name, "off", vertices, faces)
    if head.group(5) or head.group(4):   # nOFF / 4OFF: other dimensions
        facts.isolate = True
        return facts
    text = np.frombuffer(data, np.uint8, available, body)
    ends = np.flatnonzero(text == 10)
    complete = len(ends) + (len(text) > 0 and text[-1] != 10)
    if complete < vertices + faces:
        raise MeshFileError(name, f"declares {vertices} vertices and {faces} faces but holds "
                            f"{complete} lines after its counts")
    split = int(ends[vertices - 1]) + 1 if vertices else 0
    stop = int(ends[vertices + faces - 1]) if vertices + faces - 1 < len(ends) else available
    _refuse_text_nonfinite(name, data[body: body + split])
    if faces:
        index = _list_rows(name, data[body + split: body + stop], faces)
        if index is None:   # comments or colours as floats: a layout read by pymeshlab alone
            facts.isolate = True
        else:
            _refuse_indices(name, index, vertices)
    return facts


# -- STL ---------------------------------------------------------------------------------
def _check_stl(name: str, data: bytes) -> FileFacts:
    if len(data) >= 84:
        triangles = int(np.frombuffer(data, "<u4", 1, 80)[0])
        if len(data) == 84 + 50 * triangles:
            record = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("extra", "<u2")])
            corners = np.frombuffer(data, record, triangles, 84)["corners"]
            if not np.all(np.isfinite(corners)):
                raise MeshFileError(name, "a triangle has a NaN or infinite coordinate")
            return FileFacts(name, "stl", faces=triangles)
    if data[:4096].lstrip()[:5].lower() == b"solid" and b"\0" not in data[:65536]:
        if re.search(rb"(?i)vertex[ \t]+[^\n]*(nan|inf)", data):
            raise MeshFileError(name, "a triangle has a NaN or infinite coordinate")
        return FileFacts(name, "stl")
    triangles = int(np.frombuffer(data, "<u4", 1, 80)[0]) if len(data) >= 84 else 0
    raise MeshFileError(name, f"is neither ascii STL nor binary STL (a binary STL declaring {triangles} "
                        f"triangles has {84 + 50 * triangles} bytes; this file has {len(data)})")


# -- loading -----------------------------------------------------------------------------
_CHILD = r"""
import sys
import pymeshlab
ms = pymeshlab.MeshSet()
try:
    ms.load_new_mesh(sys.argv[1])
except pymeshlab.PyMeshLabException as error:
    print((str(error).strip().splitlines() or ["unreadable"])[0], file=sys.stderr)
    sys.exit(3)
"""


def child_load_seconds(size: int) -> float:
    """How long the child process may take to read a file of ``size`` bytes: 30 s plus 2 s
    per MB, some 50 times what pymeshlab needs for a valid file (about 1.7 s for a 140 MB
    OBJ), so only a reader that never ends (pymeshlab spins on some garbage files) is cut.

    Examples
    --------
    >>> child_load_seconds(0), child_load_seconds(10**8)
    (30.0, 230.0)
    """
    return 30.0 + 2.0 * size / 1e6


def _load_in_child(path: str) -> None:
    import subprocess
    limit = child_load_seconds(os.path.getsize(path))
    try:
        done = subprocess.run([sys.executable, "-c", _CHILD, path], capture_output=True, text=True,
                              timeout=limit)
    except subprocess.TimeoutExpired:
        raise MeshFileError(path, f"pymeshlab did not finish reading it in {limit:.0f} s "
                            "(it spins on some corrupt files)") from None
    if done.returncode == 3:
        raise MeshFileError(path, "pymeshlab cannot read it: " + done.stderr.strip()[-200:])
    if done.returncode < 0:
        import signal
        try:
            what = signal.Signals(-done.returncode).name
        except ValueError:
            what = f"signal {-done.returncode}"
        raise MeshFileError(path, f"pymeshlab crashed reading it ({what}): a corrupt file")
    if done.returncode:
        raise MeshFileError(path, f"pymeshlab failed reading it (exit {done.returncode}): "
                            + (done.stderr.strip().splitlines() or ["no message"])[-1][-200:])


def load(path, ms=None):
    """Load a mesh file into a MeshSet, safely: checked first (:func:`check_mesh_file`), then
    read by pymeshlab (in a child process first where the check cannot be complete), then
    checked again (vertex count as declared, finite coordinates). Faces that pymeshlab drops
    at load (degenerate ones, which use a vertex more than once) are counted in an
    :class:`~nm_filters.errors.NMFilterWarning` naming the file.

    Parameters
    ----------
    path : path-like
        Any mesh format pymeshlab reads.
    ms : pymeshlab.MeshSet, optional
        Load into this MeshSet (the new mesh becomes its current mesh); default a new one.

    Returns
    -------
    pymeshlab.MeshSet

    Raises
    ------
    FileNotFoundError, MeshFileError

    Examples
    --------
    >>> import pymeshlab, pathlib, nm_filters
    >>> bunny = pathlib.Path(pymeshlab.__file__).parent / "tests/sample_meshes/bunny.obj"
    >>> ms = nm_filters.load(bunny)   # keep the MeshSet: its meshes live with it
    >>> ms.current_mesh().vertex_number()
    28088
    """
    import pymeshlab

    facts = check_mesh_file(path)
    if facts.isolate:
        _load_in_child(facts.path)
    ms = pymeshlab.MeshSet() if ms is None else ms
    try:
        ms.load_new_mesh(facts.path)
    except pymeshlab.PyMeshLabException as error:
        raise MeshFileError(facts.path, "pymeshlab cannot read it: "
                            + (str(error).strip().splitlines() or ["unreadable"])[0]) from None
    mesh = ms.current_mesh()
    if mesh.vertex_number() == 0:
        raise MeshFileError(facts.path, "holds no vertices")
    if facts.vertices is not None and mesh.vertex_number() != facts.vertices:
        raise MeshFileError(facts.path, f"declares {facts.vertices} vertices but pymeshlab read "
                            f"{mesh.vertex_number()} (unreadable coordinates?)")
    if not np.all(np.isfinite(mesh.vertex_matrix())):
        raise MeshFileError(facts.path, "a vertex has a NaN or infinite coordinate")
    if facts.faces is not None and mesh.face_number() < facts.faces:
        _say_dropped(facts, mesh.face_number())
    return ms


def _say_dropped(facts: FileFacts, kept: int) -> None:
    """Warn that pymeshlab dropped faces at load (it keeps no face that uses a vertex twice, and
    says nothing): how many, why, and when none is left that the mesh is now a point cloud.
    Polygons are split into triangles, so the count is exact for triangle files and at
    least this many otherwise."""
    from .errors import warn
    dropped = facts.faces - kept
    warn(facts.path, f"pymeshlab dropped {dropped} of the {facts.faces} faces the file has at load: "
         "degenerate faces, which use a vertex more than once, are not kept"
         + ("; no face is left, so the mesh is a point cloud" if kept == 0 else ""))
