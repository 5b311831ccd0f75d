"""Sweeps: grids of learning runs (:mod:`.sweep`), run on a process pool or a Dask
cluster into the results database; the factorial designs (:mod:`.design`) and open
readings (:mod:`.space`) that studies sweep; the ORCA baseline's sweeps
(:mod:`.baseline`)."""
