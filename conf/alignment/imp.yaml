# @package model.network
# Implicit alignment: a learned Linear over the token axis per ViT tap (the code: five; the paper: one,
# model.network.imp_shared_projection=true), then Table I's resolution alignment.
alignment: imp
