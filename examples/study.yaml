# A fleet-sizing study over one district of a 50,000-building generated city.
#   skyrelay study examples/study.yaml --out study-out          # Ray on this machine, all cores
#   skyrelay study examples/study.yaml --out study-out --serial # no Ray: the same table
# The city is generated in-process (the same as `skyrelay world generate-city --buildings 50000
# --seed 1 -o city.json`; use `file: city.json` instead of `city:` to read that file). The region
# keeps the study to a 1 km district, so it runs in minutes: the whole city plans too (tens of ms a
# leg on one roadmap shared by the workers), but its roadmap takes ~3 CPU-minutes and 1.6 GB to build
# (once; kept beside a world given as `file:`). Add `fly: {points: 1, speedup: 20, wall_s: 600}` to
# fly the first scheduled point in the simulator (ground holds, flown makespan).
name: district fleet sizing
world:
  city: {buildings: 50000, seed: 1}
  region: [-500, -500, 500, 500]
legs: planned          # through the buildings and no-fly zones, at the cruise altitude
speed: 10              # m/s
altitude: 30           # m
scheduler_params: {generations: 30, population: 20}
grid:
  k: [1, 2, 4]             # drones per station
  cell_side: [250, 350]    # hexagon side, m (capacity: the cell perimeter at speed)
  charge_rate: [1.0]       # flight time regained per second on the charger
  parcels: [12]
  scheduler: [fjf, ga]
  seed: [0, 1]
  deadline: [180]          # s after release for a parcel to count as on time
