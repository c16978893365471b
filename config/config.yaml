# Default sandsim study: the grids of Deshpande, McMeeking, Wadley & Evans (2009),
# sections 4 (slug impact) and 5 (charges).  Every key is described, with its default,
# in workflow/schemas/config.schema.yaml.  Grid values are exact decimals: they become
# file names (results/slug/chunks/rho_init~0.1/e~0.01_0.5_0.9/v0~100_200_....nc).

outdir: results

slug:
  rho_init: [0.1, 0.3, 0.45, 0.6]
  e: [0.01, 0.5, 0.9]
  v0: [100, 200, 300, 400, 500, 600, 700, 800, 900, 1000]
  mass_per_area: 8.0      # kg m-2
  n_elements: null         # null: the library default (480, more where the front is thinner); the paper used 120
  chunk_size: 30          # grid points per simulation job: here all (e, v0) pairs of one rho_init
  solver:
    cfl: 0.5               # the slug scene's default (sandsim.scenes.slug.DEFAULT_CFL)
    dt_growth: 1.02
    volume_limit: 0.2
    stiff_volume_fraction: 1.0  # the slug scene's default (sandsim.scenes.slug.STIFF_VOLUME_FRACTION)
    wall_time_limit: 3600  # s per run; changes no result (not recorded, reruns nothing)
  profiles: []            # extra points whose profiles are kept (the figures' own are added)

charge:
  shells: [bare, dry, wet]
  standoffs: [0.1, 0.2, 0.3, 0.5, 0.7, 0.9]   # m, from the surface of the undeformed shell
  n_elements_gas: null     # null: the scene default per shell (dry 25, wet 100, bare 400)
  n_elements_sand: null    # null: the scene default (dry 400, wet 700; the paper used 400)
  gamma: 1.4
  cfl: null               # null: the scene's default
  # engineering inputs: a list each (several values sweep it: a dim of charge.nc), null: the scene's default
  charge_mass: [0.454]     # kg TNT
  charge_density: [1600]   # kg m-3
  shell_thickness: [0.12]  # m (bare: places the gauges like the shells')
  rho_init: null           # shells' sand, 1 (default 0.6)
  e: null                  # shells' sand, 1 (default 0.9)
  kappa: null              # shells' sand, Pa (default: dry 1.7e9, wet 10.7e9)
  diameter: null           # shells' sand, m (default 200e-6)
  wall_time_limit: 3600   # s per run; changes no result (not recorded, reruns nothing)

loads:                    # snakemake loads: every run's load curves for FE codes
  format: csv             # csv, k (LS-DYNA), inp (Abaqus) or rad (OpenRadioss)
  units: SI               # SI (s, Pa), mm-ms-kg (ms, GPa) or mm-s-tonne (s, MPa)

plots:
  loose_rho_init: 0.1
  dense_rho_init: 0.6
  trace_e: [0.9, 0.01]
  loose_trace_v0: [200, 500, 1000]
  dense_trace_v0: [500, 1000]
  dense_e: 0.01
  loose_profile_v0: 1000
  dense_profile_v0: 500
  n_snapshots: 6
  trace_standoffs: [0.1, 0.9]
  dpi: 150

quality:
  quick: false            # reduced work-precision study and robustness matrix (snakemake work_precision / robustness)
  robustness_workers: 2

structures:
  in_report: true         # part of the default study and report.html (false: only `snakemake structures`)
  fsi:                    # free and sandwich plates hit by the section 4 slug (sandsim.structures.study)
    sands: [loose, dense] # loose: rho_init 0.1, e 0.9; dense: rho_init 0.6, e 0.01
    v0: [100, 300, 1000]  # m s-1
    mass_ratios: [0.1, 0.3, 1, 3, 10, 100]   # free plate m_p / m
    core_strengths: [300000, 1000000, 3000000, 10000000]   # Pa, sandwich core sigma_c
    mass_per_area: 8.0    # kg m-2, the slug
    n_elements: 120       # the paper's slug mesh
    front_ratio: 1.0      # sandwich front face m_f / m
    back_ratio: 1.0       # sandwich back face m_b / m
    core_thickness: 0.05  # m
    densification: 0.8    # core densification strain
  plates:                 # the section 5.1 experiments, Fig. 10b analogue (sandsim.structures.plates)
    distances: [0.10, 0.15, 0.20, 0.25]   # m, charge centre to plate
    cases: [bare, dry, wet]
    gauge_spacing: 0.01   # m between gauge radii
    n_points: 32          # Gauss points per plate side
    n_elements_gas: null  # null: the charge scene's default
    n_elements_sand: null
    glass_density: 2500.0 # kg m-3, soda-lime glass micro-spheres
    plate:                # AL6XN, fully clamped
      thickness: 0.00314  # m
      side: 0.406         # m
      density: 8060.0     # kg m-3
      flow_stress: 365000000.0   # Pa, static 0.2 % yield
