"""Time to equilibrium of a run's history, shared by the sessile and groove reports: the rule lives in the
package (`refsph.rest`, also checked during a run with the scene field `stop_at_rest`)."""
from refsph.rest import equilibrium_time  # noqa: F401
