openapi: 3.1.0
info:
  title: mammasim
  version: 0.1.0
  description: >
    Nonlinear finite-element simulation of the breast. Units: mm, kPa, kg/m^3, m/s^2, s.
    Errors are application/problem+json (RFC 9457) with the JSON pointer of the offending
    field in `pointer`.
paths:
  /healthz:
    get:
      summary: Liveness
      responses:
        "200": {description: ok}
  /readyz:
    get:
      summary: Readiness (database reachable)
      responses:
        "200": {description: ready}
        "503": {$ref: "#/components/responses/Problem"}
  /metrics:
    get:
      summary: Prometheus text (jobs by state, queue depth, solve seconds)
      responses:
        "200": {description: text/plain; version=0.0.4}
  /v1/meshes:
    post:
      summary: Upload a volume mesh
      parameters:
        - {name: format, in: query, schema: {enum: [json, msh, vtu, vtk, inp]}, description: "default: from Content-Type (application/x-gmsh, model/vtu), else json"}
        - {name: name, in: query, schema: {type: string}}
      requestBody:
        required: true
        content:
          application/json: {}
          application/octet-stream: {}
      responses:
        "201": {description: "stored; Location names it; body: id, nodes, tets, regions (name, tets, volume_ml), node_sets, facet_sets, landmarks, quality, warnings"}
        "413": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
    get:
      summary: The tenant's meshes (summaries), newest first
      responses:
        "200": {description: "{meshes: [summary]}"}
  /v1/meshes/{id}:
    get:
      summary: Summary of an uploaded mesh
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {description: summary}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/traces:
    post:
      summary: Upload motion capture (.trc or CSV with time and <marker>_x/_y/_z columns)
      parameters:
        - {name: format, in: query, schema: {enum: [trc, csv], default: trc}}
        - {name: name, in: query, schema: {type: string}}
      requestBody: {required: true, content: {text/plain: {}}}
      responses:
        "201": {description: "stored; body: id, markers, rate_hz, frames, duration_s, gaps"}
        "413": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
    get:
      summary: The tenant's traces (summaries)
      responses:
        "200": {description: "{traces: [summary]}"}
  /v1/traces/{id}:
    get:
      summary: Summary of an uploaded trace
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {description: summary}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/jobs:
    post:
      summary: Submit an experiment definition
      parameters:
        - {name: Idempotency-Key, in: header, schema: {type: string}}
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: "#/components/schemas/JobSpec"}
      responses:
        "202": {description: queued; Location names the job, content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}}
        "200": {description: the job first submitted with this Idempotency-Key and body}
        "413": {$ref: "#/components/responses/Problem"}
        "422": {$ref: "#/components/responses/Problem"}
    get:
      summary: List jobs, newest first
      parameters:
        - {name: status, in: query, schema: {enum: [queued, running, succeeded, failed, cancelled]}}
        - {name: page_size, in: query, schema: {type: integer, minimum: 1, maximum: 500, default: 50}}
        - {name: page_token, in: query, schema: {type: string}}
      responses:
        "200": {description: "{jobs: [Job], next_page_token}"}
        "422": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}:
    get:
      summary: Status, progress, timings, error
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {content: {application/json: {schema: {$ref: "#/components/schemas/Job"}}}, description: the job}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/cancel:
    post:
      summary: Cancel (queued at once; running between Newton iterations)
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "202": {description: the job}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/result:
    get:
      summary: The result document of a succeeded job
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {description: "result (static: status, landmarks, max_displacement_mm, newton_iterations, wall_s, log; dynamic: motion, times_s, theta_deg, nipple_distance_mm, dl_fem_pct, nipples or walking; calibrate: experiment, gssm_steps, static_evaluations, refinement, best_alpha, best_materials, timings, warnings; compression: lesion_model, lesion (centroids, travel, volume, area), lesion_elements, total_elements, centroid_error, overlap, target_fit, reference (rms_mm, max_mm, max_node, rms_axis_mm, mean_offset_mm: nodal distance to a peer solver's compressed mesh given as spec.reference.mesh), budget_minutes, estimate, solve)"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/events:
    get:
      summary: Server-sent events (progress with step, iteration, residual, percent, eta_s; then finished)
      parameters: [{$ref: "#/components/parameters/id"}]
      responses:
        "200": {description: text/event-stream}
        "404": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/mesh:
    get:
      summary: Deformed mesh of a job (displacement, pressure; region, J, stresses, energy), or its deformed skin as STL; the artifacts `mammasim run` writes
      parameters:
        - {$ref: "#/components/parameters/id"}
        - {name: format, in: query, schema: {enum: [vtu, json, stl], default: vtu}}
        - {name: frame, in: query, schema: {type: integer, default: 0}}
        - {name: part, in: query, description: "breast; the lesion of a compression job (vtu: lesion mesh with displacement; json: deformed surface; stl); partial: the state a compression stopped by its budget reached (vtu, json); bra: a bra fit's fabric with strain and membrane force per triangle (vtu, stl); skin: a bra fit's skin with the contact pressure per node and face (vtu); wires: a bra fit's under-wires and gore with axial force and bending moment per beam (vtu)", schema: {enum: [breast, lesion, partial, bra, skin, wires], default: breast}}
      responses:
        "200": {description: model/vtu+xml, application/json or model/stl}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
  /v1/jobs/{id}/curves/{name}:
    get:
      summary: A named curve of the result, one of its `curves` (static, compression - residual; dynamic - nipple_distance or walking; calibrate - rmse, dl_curves, trajectories), JSON columns or CSV
      parameters:
        - {$ref: "#/components/parameters/id"}
        - {name: name, in: path, required: true, schema: {type: string}}
        - {name: format, in: query, schema: {enum: [json, csv], default: json}}
      responses:
        "200": {description: "columns as JSON arrays, or CSV"}
        "404": {$ref: "#/components/responses/Problem"}
        "409": {$ref: "#/components/responses/Problem"}
components:
  parameters:
    id: {name: id, in: path, required: true, schema: {type: string, format: uuid}}
  responses:
    Problem:
      description: RFC 9457 problem
      content:
        application/problem+json:
          schema:
            type: object
            properties:
              type: {type: string}
              title: {type: string}
              status: {type: integer}
              detail: {type: string}
              pointer: {type: string}
  schemas:
    Job:
      type: object
      properties:
        id: {type: string}
        kind: {type: string}
        status: {enum: [queued, running, succeeded, failed, cancelled]}
        attempts: {type: integer}
        progress: {type: object}
        error: {type: object}
        plan:
          type: object
          description: what compiling the spec at submission found
          properties:
            kind: {type: string}
            nodes: {type: integer}
            tets: {type: integer}
            equations: {type: integer}
            estimate_minutes: {type: number}
            warnings: {type: array, items: {type: string}}
        created_at_ms: {type: integer}
        started_at_ms: {type: integer}
        finished_at_ms: {type: integer}
    JobSpec:
      type: object
      required: [kind]
      description: "An experiment definition; see README and examples/ (kind: static, dynamic, calibrate, compression, bra_fit)."
      properties:
        kind: {enum: [static, dynamic, calibrate, compression, bra_fit]}
