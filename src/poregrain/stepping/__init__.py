"""Stepping: the drivers that run the physics phases step after step, one per execution mode.

- :mod:`~poregrain.stepping.arrays`: the named bundles of arrays the drivers take
  (`GrainArrays`, `PairArrays`, `FluidArrays`, `TeamArrays`).
- :mod:`~poregrain.stepping.serial`: one core.
- :mod:`~poregrain.stepping.regions`: several threads, two parallel regions per step.
- :mod:`~poregrain.stepping.team`: several threads in one parallel region per chunk of
  steps, phases separated by the spin barrier of :mod:`~poregrain.stepping.barrier`.
- :mod:`~poregrain.stepping.execution`: the execution objects (`Serial`, `TwoRegion`,
  `Team`) that own the thread blocks, their buffers, the work split and the fallback, and
  call the driver.

Every driver handles dry, coupled and prescribed-fluid steps by a flag (``fluid_on``; the
fluid's own mode picks coupled or prescribed inside its phases), calls the grain phases of
:mod:`poregrain.grains.engine` and the one fluid step of :mod:`poregrain.fluid.step`.
"""
