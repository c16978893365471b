$schema: "https://json-schema.org/draft/2020-12/schema"
description: >
  Configuration of the sandsim study pipeline (Deshpande, McMeeking, Wadley & Evans 2009):
  the section 4 slug-impact grid and the section 5 charges, their solver settings, and the
  selections shown in the figures. Every key has a default; unknown keys are errors.
  Numbers must be finite (NaN and infinity are errors) and lie within the bounds the
  library checks (sandsim.build_slug / build_charge); the workflow also sets up every
  planned run through those checks before any job starts.
type: object
additionalProperties: false
default: {}
properties:
  outdir:
    description: >
      Folder (relative to the working directory) that receives every output: chunk and
      per-shell files, slug.nc, charge.nc, figures/, logs/ and report.html.
    type: string
    pattern: "^[A-Za-z0-9_./][A-Za-z0-9_./-]*$"
    default: results

  slug:
    description: Section 4 slug impact on a rigid target (sandsim.run_slug), one run per grid point.
    type: object
    additionalProperties: false
    default: {}
    properties:
      rho_init:
        description: Initial relative densities of the slug (exact decimals, used in file names), each in (0, 0.65].
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 0.65}
        default: [0.1, 0.3, 0.45, 0.6]
      e:
        description: Coefficients of restitution (exact decimals), each in (0, 1].
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
        default: [0.01, 0.5, 0.9]
      v0:
        description: Impact speeds [m s-1] (exact decimals, no linspace), each in (0, 5000].
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 5000}
        default: [100, 200, 300, 400, 500, 600, 700, 800, 900, 1000]
      mass_per_area:
        description: Slug mass per unit area m [kg m-2] (paper 8), finite and > 0.
        type: number
        exclusiveMinimum: 0
        default: 8.0
      n_elements:
        description: >
          Number of elements in the slug, in [2, 30000); null keeps the library default per grid
          point (sandsim.scenes.slug.default_n_elements: 480, chosen by the work-precision study
          for 1 % accuracy, or enough for two elements across the steady densification front where
          it is thinner, 521 at e = 0.01, at most 960; the paper used 120). The library accepts up
          to 10^6, but the cost of a run grows about as the square of the count (more elements,
          each with a shorter stable step): 30000 is the study's practical limit.
        type: [integer, "null"]
        minimum: 2
        exclusiveMaximum: 30000
        default: null
      chunk_size:
        description: >
          Most grid points a new simulation job runs, all of one rho_init: whole rows of v0 values for
          as many e values as it holds, else balanced parts of the v0 values for one e. Each job costs
          about 0.5 s of start-up (imports, loading the kernel), so fewer, larger chunks are faster on
          few cores. Existing chunk files are re-used whatever their size, so changing it recomputes
          nothing.
        type: integer
        minimum: 1
        maximum: 1000
        default: 30
      solver:
        description: Integrator settings of the slug runs (sandsim.SolverSettings); a change reruns every slug chunk.
        type: object
        additionalProperties: false
        default: {}
        properties:
          cfl:
            description: >
              Safety factor on the stable time step, in (0, 1] (default 0.5, the slug scene's
              default, sandsim.scenes.slug.DEFAULT_CFL, chosen with its 480 elements by the
              work-precision study).
            type: number
            exclusiveMinimum: 0
            maximum: 1
            default: 0.5
          dt_growth:
            description: Largest ratio of one time step to the previous one, in (1, 10].
            type: number
            exclusiveMinimum: 1
            maximum: 10
            default: 1.02
          volume_limit:
            description: Largest fractional volume change of an element in one step, in (0, 1].
            type: number
            exclusiveMinimum: 0
            maximum: 1
            default: 0.2
          stiff_volume_fraction:
            description: >
              Volume limit of consolidated sand as a fraction of volume_limit, in (0, 1] (default 1,
              the slug scene's default, sandsim.scenes.slug.STIFF_VOLUME_FRACTION).
            type: number
            exclusiveMinimum: 0
            maximum: 1
            default: 1.0
          wall_time_limit:
            description: >
              Wall-clock limit of one slug run [s], in (0, 2592000] (sandsim.SolverSettings.wall_time_limit):
              a run estimated to need longer is refused before any job starts, one that passes it fails
              its job. It changes no result, so it is not recorded and a change reruns nothing.
            type: number
            exclusiveMinimum: 0
            maximum: 2592000
            default: 3600
      profiles:
        description: >
          Extra grid points (beyond those the figures need) whose velocity and density
          profiles are kept in slug.nc; each must be on the grid.
        type: array
        default: []
        items:
          type: object
          additionalProperties: false
          required: [rho_init, e, v0]
          properties:
            rho_init: {type: number, description: Initial relative density of the point., default: 0.1}
            e: {type: number, description: Coefficient of restitution of the point., default: 0.9}
            v0: {type: number, description: "Impact speed of the point [m s-1].", default: 1000}

  charge:
    description: Section 5 charges (sandsim.run_charge), one run per shell serving every stand-off.
    type: object
    additionalProperties: false
    default: {}
    properties:
      shells:
        description: Charge configurations to run; an empty list skips the charge study.
        type: array
        uniqueItems: true
        items: {type: string, enum: [bare, dry, wet]}
        default: [bare, dry, wet]
      standoffs:
        description: >
          Gauge stand-offs s [m] from the surface of the undeformed shell (exact decimals), each in
          (0, 3]. Farther gauges are not passed by the sand within the charge scene's time limit
          (20 ms: a wet shell passes a gauge at 5 m after 16 ms and stops with an error at 10 m),
          and the bare charge's air mesh grows with the farthest gauge (a 3 m gauge takes about
          ten minutes).
        type: array
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 3}
        default: [0.1, 0.2, 0.3, 0.5, 0.7, 0.9]
      n_elements_gas:
        description: >
          Elements in the detonation products; null keeps the scene default per shell
          (sandsim.scenes.charge.DEFAULT_MESH: dry 25, wet 100, bare 400; the paper used 100);
          in [2, 100000], the library's range.
        type: [integer, "null"]
        minimum: 2
        maximum: 100000
        default: null
      n_elements_sand:
        description: >
          Elements in the sand shell; null keeps the scene default (dry 400, wet 700, chosen for
          1 % accuracy; the paper used 400); in [2, 100000], the library's range.
        type: [integer, "null"]
        minimum: 2
        maximum: 100000
        default: null
      gamma:
        description: >
          Ratio of specific heats of the detonation products, in (1, 5] (the paper omits it; 1.4
          reproduces it); null keeps the scene default.
        type: [number, "null"]
        exclusiveMinimum: 1
        maximum: 5
        default: 1.4
      cfl:
        description: Safety factor on the stable time step of the charge runs, in (0, 1]; null keeps the scene default.
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1
        default: null
      charge_mass:
        description: >
          Charge mass W [kg TNT] (sandsim.run_charge's charge_mass), each in (0, 1000]; several values sweep it (a dim of charge.nc); null keeps the scene default, 0.454 kg.
        type: [array, "null"]
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 1000}
        default: [0.454]
      charge_density:
        description: >
          Charge density [kg m-3], each in [100, 5000]; with the mass it sets the charge radius; several values sweep it; null keeps the scene default, 1600 kg m-3.
        type: [array, "null"]
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 100, maximum: 5000}
        default: [1600]
      shell_thickness:
        description: >
          Sand shell thickness h [m], each in [0, 10] (0 only for bare, where it only places the gauges: r = r_charge + h + s); several values sweep it; null keeps the scene default, 0.12 m.
        type: [array, "null"]
        minItems: 1
        uniqueItems: true
        items: {type: number, minimum: 0, maximum: 10}
        default: [0.12]
      rho_init:
        description: >
          Initial relative density of the shells' sand [1], each in (0, rho_crit] (0.6 for the section 5 sands); dry and wet only; several values sweep it; null keeps each shell's default, 0.6.
        type: [array, "null"]
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 0.74}
        default: null
      e:
        description: >
          Coefficient of restitution of the shells' sand [1], each in (0, 1]; dry and wet only; several values sweep it; null keeps each shell's default, 0.9.
        type: [array, "null"]
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 1}
        default: null
      kappa:
        description: >
          Consolidation bulk modulus of the shells' sand [Pa] (Eq. 3.23), each > 0; dry and wet only; several values sweep it; null keeps each shell's default (dry 1.7e9, wet 10.7e9).
        type: [array, "null"]
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 10000000000000.0}
        default: null
      diameter:
        description: >
          Grain diameter of the shells' sand [m], each > 0; dry and wet only; several values sweep it; null keeps each shell's default, 200e-6.
        type: [array, "null"]
        minItems: 1
        uniqueItems: true
        items: {type: number, exclusiveMinimum: 0, maximum: 0.1}
        default: null
      wall_time_limit:
        description: >
          Wall-clock limit of one charge run [s], in (0, 2592000] (sandsim.run_charge's
          wall_time_limit): a run that passes it fails its job. It changes no result, so it is not
          recorded and a change reruns nothing.
        type: number
        exclusiveMinimum: 0
        maximum: 2592000
        default: 3600

  loads:
    description: Load curves of the 'loads' target (sandsim.loads, as 'sandsim export' writes them).
    type: object
    additionalProperties: false
    default: {}
    properties:
      format:
        description: >
          File format, by its extension: csv (time and pressure columns), k (LS-DYNA *DEFINE_CURVE),
          inp (Abaqus *AMPLITUDE) or rad (OpenRadioss /FUNCT).
        type: string
        enum: [csv, k, inp, rad]
        default: csv
      units:
        description: Unit system of the curves, SI (s, Pa), mm-ms-kg (ms, GPa) or mm-s-tonne (s, MPa).
        type: string
        enum: [SI, mm-ms-kg, mm-s-tonne]
        default: SI

  plots:
    description: What the figures show. Values not on the grid are replaced by the nearest grid value.
    type: object
    additionalProperties: false
    default: {}
    properties:
      loose_rho_init:
        description: Initial relative density of the loose slug (Figs. 6, 7, 8).
        type: number
        exclusiveMinimum: 0
        default: 0.1
      dense_rho_init:
        description: Initial relative density of the dense slug (Figs. 6b, 9).
        type: number
        exclusiveMinimum: 0
        default: 0.6
      trace_e:
        description: Coefficients of restitution compared in Figs. 6a, 7 and 8 (one panel each).
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [0.9, 0.01]
      loose_trace_v0:
        description: "Impact speeds [m s-1] of the loose-slug pressure traces (Fig. 6a)."
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [200, 500, 1000]
      dense_trace_v0:
        description: "Impact speeds [m s-1] of the dense-slug pressure traces (Fig. 9a)."
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [500, 1000]
      dense_e:
        description: Coefficient of restitution of the dense slug (Fig. 9).
        type: number
        exclusiveMinimum: 0
        default: 0.01
      loose_profile_v0:
        description: "Impact speed [m s-1] of the loose-slug profiles (Figs. 7, 8)."
        type: number
        exclusiveMinimum: 0
        default: 1000
      dense_profile_v0:
        description: "Impact speed [m s-1] of the dense-slug velocity profiles (Fig. 9b)."
        type: number
        exclusiveMinimum: 0
        default: 500
      n_snapshots:
        description: Number of profile snapshots drawn per panel (Figs. 7, 8, 9b).
        type: integer
        minimum: 1
        maximum: 20
        default: 6
      trace_standoffs:
        description: "Stand-offs [m] of the charge pressure traces (Figs. 13, 14, 16)."
        type: array
        minItems: 1
        items: {type: number, exclusiveMinimum: 0}
        default: [0.1, 0.9]
      dpi:
        description: Resolution of the PNG figures [dots per inch].
        type: integer
        minimum: 50
        maximum: 600
        default: 150

  quality:
    description: Settings of the quality targets `snakemake work_precision` (work-precision study) and `snakemake robustness` (robustness matrix).
    type: object
    additionalProperties: false
    default: {}
    properties:
      quick:
        description: Run the reduced work-precision study and robustness matrix (as CI does) instead of the full ones.
        type: boolean
        default: false
      robustness_workers:
        description: Worker processes of the robustness matrix (each cell runs in its own process with a time limit).
        type: integer
        minimum: 1
        maximum: 64
        default: 2

  structures:
    description: >
      Structures target (`snakemake structures`, sandsim.structures): the FSI study of free and sandwich
      plates in the slug scene and the plate deflections of the section 5.1 experiments (Fig. 10b analogue).
    type: object
    additionalProperties: false
    default: {}
    properties:
      in_report:
        description: Run the structures target with the default study and show its figures in report.html.
        type: boolean
        default: true
      fsi:
        description: FSI study (sandsim.structures.study.run_fsi_study); every point is a run of sandsim.run_slug.
        type: object
        additionalProperties: false
        default: {}
        properties:
          sands:
            description: Slug sands, loose (rho_init 0.1, e 0.9) and/or dense (rho_init 0.6, e 0.01).
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: string, enum: [loose, dense]}
            default: [loose, dense]
          v0:
            description: Impact speeds [m s-1], each in (0, 1e4].
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 10000}
            default: [100, 300, 1000]
          mass_ratios:
            description: Free-plate mass over slug mass per area, m_p/m, each in (0, 1e4].
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 10000}
            default: [0.1, 0.3, 1, 3, 10, 100]
          core_strengths:
            description: Sandwich core crushing strengths sigma_c [Pa], each in (0, 1e10].
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 10000000000}
            default: [300000, 1000000, 3000000, 10000000]
          mass_per_area:
            description: Slug mass per area m [kg m-2], in (0, 1e4].
            type: number
            exclusiveMinimum: 0
            maximum: 10000
            default: 8.0
          n_elements:
            description: Slug elements, in [8, 4000] (the paper used 120).
            type: integer
            minimum: 8
            maximum: 4000
            default: 120
          front_ratio:
            description: Sandwich front-face mass over slug mass, m_f/m, in (0, 1e4].
            type: number
            exclusiveMinimum: 0
            maximum: 10000
            default: 1.0
          back_ratio:
            description: Sandwich back-face mass over slug mass, m_b/m, in (0, 1e4].
            type: number
            exclusiveMinimum: 0
            maximum: 10000
            default: 1.0
          core_thickness:
            description: Sandwich core thickness h [m], in (0, 10].
            type: number
            exclusiveMinimum: 0
            maximum: 10
            default: 0.05
          densification:
            description: Core densification strain, in (0, 1).
            type: number
            exclusiveMinimum: 0
            exclusiveMaximum: 1
            default: 0.8
      plates:
        description: Section 5.1 experiments (sandsim.structures.plates.run_experiments), one charge run per case.
        type: object
        additionalProperties: false
        default: {}
        properties:
          distances:
            description: Distances R [m] from the charge centre to the plate, each beyond the charge or its shell (> 0.0762 m with a shell) and at most 10 m.
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: number, exclusiveMinimum: 0, maximum: 10}
            default: [0.10, 0.15, 0.20, 0.25]
          cases:
            description: Charges, bare and/or in a dry or wet shell of glass micro-spheres.
            type: array
            minItems: 1
            uniqueItems: true
            items: {type: string, enum: [bare, dry, wet]}
            default: [bare, dry, wet]
          gauge_spacing:
            description: Spacing of the gauge radii [m], in (0, 0.1].
            type: number
            exclusiveMinimum: 0
            maximum: 0.1
            default: 0.01
          n_points:
            description: Gauss-Legendre points per plate side for the impulse over the plate, in [2, 400].
            type: integer
            minimum: 2
            maximum: 400
            default: 32
          n_elements_gas:
            description: Gas elements of the charges (null - the scene's default per case).
            type: [integer, "null"]
            minimum: 4
            default: null
          n_elements_sand:
            description: Shell elements of the dry and wet charges (null - the scene's default).
            type: [integer, "null"]
            minimum: 4
            default: null
          glass_density:
            description: Solid density of the glass micro-spheres [kg m-3] (soda-lime glass 2500; the paper's calculations used 2700).
            type: number
            exclusiveMinimum: 0
            maximum: 30000
            default: 2500.0
          plate:
            description: The fully clamped square plate (AL6XN of section 5.1).
            type: object
            additionalProperties: false
            default: {}
            properties:
              thickness:
                description: Plate thickness t [m], in (0, 1] and below a tenth of the side.
                type: number
                exclusiveMinimum: 0
                maximum: 1
                default: 0.00314
              side:
                description: Plate side L [m], in (0, 100].
                type: number
                exclusiveMinimum: 0
                maximum: 100
                default: 0.406
              density:
                description: Plate density [kg m-3] (AL6XN 8060).
                type: number
                exclusiveMinimum: 0
                maximum: 30000
                default: 8060.0
              flow_stress:
                description: Plate flow stress sigma_0 [Pa] (AL6XN static 0.2 % yield 365 MPa).
                type: number
                exclusiveMinimum: 0
                maximum: 100000000000
                default: 365000000.0
