"""wfiris from Python: Wavefront Coded iris cameras, iris recognition and the imaging-volume experiment.

Everything here is the Rust library (the native module ``wfiris._wfiris``); this package adds only conveniences
over its results (``as_dataframe``). Units are in the names: distances in inches (``distances_in``), spatial
frequencies in cycles/mm at the sensor (``freqs_lpmm``), lengths at the sensor in µm (``x_um``).

>>> import wfiris
>>> cam = wfiris.Camera.preset("wfc-cubic")
>>> cam.mtf(distances_in=[20, 25], freqs_lpmm=[10, 40]).shape
(2, 2)
"""

from ._wfiris import (  # noqa: F401
    Camera,
    Decoder,
    Encoded,
    Gallery,
    PopulationSweep,
    Recognizer,
    SweepChunk,
    Template,
    __version__,
    design,
    design_config,
    design_report,
    enrolment_capture,
    read_image,
    simulate,
    simulate_population,
    volume,
)

__all__ = [
    "Camera",
    "Decoder",
    "Encoded",
    "Gallery",
    "PopulationSweep",
    "Recognizer",
    "SweepChunk",
    "Template",
    "design",
    "design_config",
    "design_report",
    "enrolment_capture",
    "read_image",
    "simulate",
    "simulate_population",
    "volume",
    "as_dataframe",
]


def as_dataframe(result):
    """One row per (camera, distance) of a ``simulate`` or ``simulate_population`` result, as a pandas DataFrame.

    The per-camera fields that are not per-distance rows (the depth of field, the range) are repeated on each row.
    Needs pandas (``pip install pandas``).
    """
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("as_dataframe needs pandas: pip install pandas") from e
    records = []
    for cam in result["cameras"]:
        scalars = {k: v for k, v in cam.items() if not isinstance(v, (list, dict))}
        for row in cam.get("rows", []):
            flat = {k: v for k, v in row.items() if not isinstance(v, (list, dict))}
            records.append({**scalars, **flat})
    return pd.DataFrame.from_records(records)
