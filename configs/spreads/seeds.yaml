# Seeds only: run i flies sensor-noise and turbulence seed 0 + i on the nominal vehicle.
seed: 0
