# The do-nothing baseline: every panorama taken as upright (pitch = roll = 0). Its test/image/* keys score
# the tilted input as the upright image: the floor a generated image must beat.
_target_: upright.methods.IdentityMethod
