"""Walton–Braun (reload rule ``hold``) that claims ``rests = True``: its unloading branch K₂ is
elastic, so a column that looks at rest parts a contact again later, and freezing it loses
collisions (colsim.testing must fail ``rests``)."""

import dataclasses

import colsim

WALTON = colsim.get_law("walton_braun")

PARAMETERS = tuple(dataclasses.replace(p, default="hold") if p.name == "reload" else p for p in WALTON.parameters)

LAW = dataclasses.replace(WALTON, name="rests_claimed", parameters=PARAMETERS, rests=True)


@colsim.hookimpl
def colsim_register_contact_laws(register):
    register(LAW)
