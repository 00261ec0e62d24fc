"""The published-figure and closed-form checks, installed with beamtracer (``beamtracer
validate``; they need scipy: ``pip install 'beamtracer[validate]'``).

Each check is a module ``validation.<name>`` with ``run(quick, out) -> dict``; the shared rows,
summaries and runner are in :mod:`validation._common`, the reference tables in
``validation/data``. One check runs alone as ``python -m validation.<name> [--quick] [--out
DIR]`` (or, in a source checkout, ``python validation/<name>.py``).
"""
