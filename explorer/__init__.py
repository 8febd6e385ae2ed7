"""eigenfoil's user-facing layer (installed as ``eigenfoil.explorer``): the ``eigenfoil`` command line
(:mod:`.cli`), the analysis behind the browser explorer (:mod:`.analysis`, no GUI), its viser app (:mod:`.app`),
its plots (:mod:`.figures`), the scene and colours shared with the Rerun recordings (:mod:`.scene`), the recordings
(:mod:`.recording`, :mod:`.blueprint`, :mod:`.rerun_plots`) and the local viewers (:mod:`.viewer`).

The numerics live in ``eigenfoil.core``; nothing there imports this package.
"""
