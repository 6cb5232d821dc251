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
        penalty_ls_bar: {type: number, exclusiveMinimum: 0, default: 0.958}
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
required: [papers, rod, calibration, simulation, sampling]
