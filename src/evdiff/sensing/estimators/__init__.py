"""Side-slip and speed estimators (docs/sensing.md section 3). Each module has ``NAME``, a
pydantic ``Settings``, ``pack(vehicle, ts, settings) -> ep``, ``initial_state(ep, vx0) -> es``
and the compiled ``estimate(ep, es, meas)``, which reads the sensed measurement and writes
its estimates over the side slip, vy and vx rows. :mod:`.registry` finds them by name."""
