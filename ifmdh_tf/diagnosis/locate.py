"""Location stage (placeholder until implemented)."""


def locate(su, final, resid, noise, opts):
    return []
