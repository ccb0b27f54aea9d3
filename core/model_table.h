/* model_table: the built-in swimmer physics, one line each (no include
 * guard: core/model.h and core/model_registry.c expand it with their own
 * GD_MODEL).  The order is the order of GET /v1/models and of the presets.
 * GD_MODEL(id) names the descriptor gd_model_<id> of core/model_<id>.c. */
GD_MODEL(purcell)
GD_MODEL(perfect_fluid)
