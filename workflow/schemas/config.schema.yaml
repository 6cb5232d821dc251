$schema: "https://json-schema.org/draft/2020-12/schema"
description: paperfold experiment configuration
type: object
properties:
  papers:
    type: object
    minProperties: 1
    additionalProperties:
      type: object
      properties:
        length: {type: number, exclusiveMinimum: 0, description: "length along the fold direction [m]"}
        width: {type: number, exclusiveMinimum: 0, description: "width [m]"}
        lgb: {type: number, exclusiveMinimum: 0, description: "gravito-bending length [m]"}
        penalty_ls_bar: {type: number, minimum: 0, default: 0.958, description: "l_s penalty threshold; 0: no penalty region"}
        start_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2, description: "own start (x, z) [m]"}
      required: [length, width, lgb]
      additionalProperties: false
  rod:
    type: object
    properties:
      n_edges: {type: integer, minimum: 10}
    required: [n_edges]
  calibration:
    type: object
    properties:
      n_edges: {type: integer, minimum: 50}
      lbar_min: {type: number, exclusiveMinimum: 0}
      lbar_max: {type: number, exclusiveMinimum: 0, maximum: 12}
      n_points: {type: integer, minimum: 2}
    required: [n_edges, lbar_min, lbar_max, n_points]
    additionalProperties: false
  simulation:
    type: object
    properties:
      lgb: {type: number, exclusiveMinimum: 0}
      thickness: {type: number, exclusiveMinimum: 0}
      density: {type: number, exclusiveMinimum: 0}
      width: {type: number, exclusiveMinimum: 0}
    required: [lgb, thickness, density, width]
    additionalProperties: false
  sampling:
    type: object
    properties:
      ls_min: {type: number, exclusiveMinimum: 0}
      ls_max: {type: number, exclusiveMinimum: 0, maximum: 6.84}
      ls_step: {type: number, exclusiveMinimum: 0}
      step: {type: number, exclusiveMinimum: 0, maximum: 0.5}
      dl: {type: number, exclusiveMinimum: 0, maximum: 0.1}
      min_edges: {type: integer, minimum: 8}
      n_shards: {type: integer, minimum: 1}
    required: [ls_min, ls_max, ls_step, step, dl, min_edges, n_shards]
    additionalProperties: false
  evaluation:
    type: object
    properties:
      holdout_every: {type: integer, minimum: 1, description: "every n-th mid-grid l_s family is held out"}
    required: [holdout_every]
    additionalProperties: false
  training:
    type: object
    properties:
      seed: {type: integer}
      hidden: {type: array, items: {type: integer, minimum: 1}, minItems: 1}
      val_fraction: {type: number, exclusiveMinimum: 0, exclusiveMaximum: 1}
      batch_start: {type: integer, minimum: 1}
      batch_max: {type: integer, minimum: 1}
      lr_adam: {type: number, exclusiveMinimum: 0}
      lr_sgd: {type: number, exclusiveMinimum: 0}
      momentum: {type: number, minimum: 0, maximum: 1}
      epochs: {type: integer, minimum: 1}
      patience: {type: integer, minimum: 1}
      final_loss: {type: number, exclusiveMinimum: 0}
      final_epochs: {type: integer, minimum: 0}
      threads: {type: integer, minimum: 1}
      tolerance: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 3, maxItems: 3}
    required: [seed, epochs, final_epochs, patience, threads]
    additionalProperties: false
  planning:
    type: object
    properties:
      delta_m: {type: number, exclusiveMinimum: 0}
      start_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
      goal_offset_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
      n_points: {type: integer, minimum: 2}
      mu_s: {type: number, minimum: 0}
      grid_spacing_bar: {type: number, exclusiveMinimum: 0}
      search: {enum: [dijkstra, ucs]}
      height_penalty:
        type: object
        properties:
          z_min_m: {type: number, minimum: 0}
          weight: {type: number, minimum: 0}
        additionalProperties: false
      length_margin_m: {type: number, minimum: 0, default: 0.01, description: "flat part kept on the table [m]: l_s <= length - margin"}
      lgb_sweep:
        type: object
        properties:
          paper: {type: string}
          crease: {type: string, pattern: "^(half|[0-9]*\\.?[0-9]+)$"}
          lgb_m: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1}
        required: [paper, crease, lgb_m]
        additionalProperties: false
      scenarios: {type: array, items: {type: string, pattern: "^[A-Za-z0-9]+_(half|[0-9]*\\.?[0-9]+)$"}}
    required: [delta_m, start_m, goal_offset_m, n_points, mu_s, grid_spacing_bar, search, scenarios]
    additionalProperties: false
  robot:
    type: object
    properties:
      base_position: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
      base_rotation_deg: {type: array, items: {type: number}, minItems: 3, maxItems: 3}
      euler_order: {type: string, pattern: "^[xyzXYZ]{3}$"}
    required: [base_position, base_rotation_deg]
    additionalProperties: false
  verification:
    type: object
    properties:
      points: {type: integer, minimum: 2, default: 16, description: "DER re-solves along each trajectory"}
    additionalProperties: false
    default: {points: 16}
  online:
    description: the online module (camera, rendering, perception, closed-loop MPC); src/paperfold/online/
    type: object
    properties:
      camera:
        type: object
        properties:
          resolution: {type: array, items: {type: integer, minimum: 16}, minItems: 2, maxItems: 2}
          fx: {type: number, exclusiveMinimum: 0}
          fy: {type: number, exclusiveMinimum: 0}
          cx: {type: number}
          cy: {type: number}
          distortion: {type: array, items: {type: number}, minItems: 5, maxItems: 5}
          distort: {type: boolean}
          height_m: {type: number, exclusiveMinimum: 0}
          position_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
        required: [resolution, fx, fy, cx, cy, height_m, position_m]
        additionalProperties: false
      render:
        type: object
        properties:
          supersample: {type: integer, minimum: 1, maximum: 16}
          noise_sigma: {type: number, minimum: 0}
          gradient: {type: number, minimum: 0, maximum: 1}
          gradient_deg: {type: number}
          vignette: {type: number, minimum: 0, maximum: 1}
          table_bgr: {type: array, items: {type: integer, minimum: 0, maximum: 255}, minItems: 3, maxItems: 3}
          paper_bgr: {type: array, items: {type: integer, minimum: 0, maximum: 255}, minItems: 3, maxItems: 3}
        additionalProperties: false
      perception:
        type: object
        properties:
          hsv_lower: {type: array, items: {type: integer, minimum: 0, maximum: 255}, minItems: 3, maxItems: 3}
          hsv_upper: {type: array, items: {type: integer, minimum: 0, maximum: 255}, minItems: 3, maxItems: 3}
          dark_value: {type: number, minimum: 0}
          min_area_px: {type: integer, minimum: 1}
        additionalProperties: false
      mpc:
        type: object
        properties:
          n_parts: {type: integer, minimum: 1}
          max_start_shift_m: {type: number, minimum: 0}
          window_margin_m: {type: number, exclusiveMinimum: 0}
        additionalProperties: false
    additionalProperties: false
required: [papers, rod, calibration, simulation, sampling, evaluation, training, planning, robot]
