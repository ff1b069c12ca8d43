"""Every expression of the original's 14 game files (mxgmn/BeyondTheGrid
games/*.lisp), copied out by hand as test data: sensors and lets (in file
order, so each sees the ones before it), policies (the active one, which
is the last uncommented policy form, and the commented-out alternatives),
event handlers, patterns, the global onFrame and the setup lines (the
level rules `apply`/`markov`/`par`/`for apply` are data, not expressions).

`tiles`: the game uses tile constructs (`tile`, `changeTileTo`, `par`).
"""

CAT = {
    "vars": [("sensor", "prey", "(closest self Mouse all)"),
             ("let", "timer", "(uniform 0 600)"),
             ("let", "chase", "true")],
    "policy": """(seq
        (-= timer 1.0)
        (if (< timer 0.0) (seq (= timer 300.0) (= chase (not chase))))
        (if
            (and chase (!= none prey)) (goto prey)
            (go randomDirection)))""",
}

MOUSE_COLLIDES_CAT = "(if (Cat #0) (damage self 1.0 #0))"

GAMES = {
    "MouseCats": {
        "templates": ["Mouse", "Cat"], "player": "Mouse", "tiles": False,
        "Mouse": {
            "onCollision": MOUSE_COLLIDES_CAT,
            "vars": [("sensor", "cat", "(closest self Cat all)")],
            "functions": ["raydist", "turn", "rundist"],
            "patterns": ["(== none cat)"],
            "policy": "(if (< constant (rundist (dir self) Cat)) (go (- (left (maxDirection (rundist #0 Cat))) (maxDirection (raydist (left (- (dir cat) #0)))))) (if (< (raydist (dir self)) (x2 (raydist (to cat)))) (if (< constant (rundist (to cat) Cat)) (goto cat) (go (maxDirection (rundist #0 Cat)))) (go (dir self))))",
            "alternatives": [
                "(go (dir self))",
                "(if (< 3.0 (distance self cat)) (go (left (- dir (dir cat)))) (go (maxDirection (rundist #0 Cat))))",
            ],
        },
        "Cat": CAT,
        "onFrame": "(foreach Mouse (reward 1.0))",
        "setup": ["(position (create Mouse) 0 0)",
                  "(for 12 (position (create Cat) (* 4.0 randomDirection)))"],
    },
    "Football": {
        "templates": ["GoalA", "GoalB", "Ball", "PlayerA", "PlayerB"], "player": "PlayerB",
        "tiles": False,
        "GoalA": {}, "GoalB": {},
        "Ball": {
            "onCollision": """(if
                (or (PlayerA #0) (PlayerB #0))
                (putOn self #0)

                (or (GoalA #0) (GoalB #0))
                (seq
                    (if (GoalA #0) (reward 1.0) (reward -1.0))
                    ; A fresh ball clears its velocity after a goal.
                    (destroy self)
                    (position (create Ball) 0 0)
                    (foreach PlayerA (position #1 (uniform -13 -1) (uniform -10 10)))
                    (foreach PlayerB (position #1 (uniform 1 13) (uniform -10 10)))))""",
        },
        "PlayerA": {
            "onUse": "(throw self dir)",
            "onCollision": "(if (and (or (PlayerA #0) (PlayerB #0)) (!= equipped none)) (throw self randomDirection))",
            "vars": [("sensor", "a", "all"),
                     ("sensor", "ball", "(closest self Ball a)"),
                     ("sensor", "home", "(closest self GoalA a)"),
                     ("sensor", "goal", "(closest self GoalB a)"),
                     ("sensor", "goalAhead", "(== (beamcast dir) goal)"),
                     ("sensor", "friendAhead", "(PlayerA (beamcast dir))"),
                     ("sensor", "empty", "(== none equipped)"),
                     ("sensor", "friend", "(closest self PlayerA a)"),
                     ("sensor", "enemy", "(closest self PlayerB a)"),
                     ("sensor", "teamLeader", "(closest self (and (PlayerA #0) (Ball (equipped #0))) a)"),
                     ("sensor", "enemyLeader", "(closest self (and (PlayerB #0) (Ball (equipped #0))) a)"),
                     ("let", "target", "none")],
            "policy": """(seq
                ; Prefer the loose ball, then its carrier on either team.
                (= target ball)
                (if (== target none) (= target teamLeader))
                (if (== target none) (= target enemyLeader))
                (if
                    empty
                    (if
                        (or (== (closest ball PlayerA all) self) (== (closest enemyLeader PlayerA all) self) (< (dotproduct (dir enemyLeader) (to enemyLeader)) 0.0))
                        (goto target)

                        (== (closest home PlayerA all) self)
                        (if (near self home) (turn (to target)) (goto home))

                        (< (distance self target) 5.0)
                        (go (from friend))

                        (goto target)
                    )

                    (and goalAhead (< (distance self goal) 5.0))
                    use

                    friendAhead
                    use

                    (and (< (distance self enemy) 2.5) (< (distance enemy goal) (distance self goal)))
                    (go (+ (x2 (from enemy)) (to goal)))

                    (goto goal)))""",
        },
        "PlayerB": {
            "onUse": "(throw self dir)",
            "onCollision": "(if (and (or (PlayerA #0) (PlayerB #0)) (!= equipped none)) (throw self randomDirection))",
            "vars": [("sensor", "a", "all"),
                     ("sensor", "ball", "(closest self Ball a)"),
                     ("sensor", "home", "(closest self GoalB a)"),
                     ("sensor", "goal", "(closest self GoalA a)"),
                     ("sensor", "goalAhead", "(== (beamcast dir) goal)"),
                     ("sensor", "friendAhead", "(PlayerB (beamcast dir))"),
                     ("sensor", "empty", "(== none equipped)")],
            "patterns": ["(== none home)", "(== none goal)"],
            "policy": "(if empty (if (< (distance self home) 3) (goto ball) (goto home)) (if goalAhead use (goto goal)))",
            "alternatives": [],
        },
        "setup": ["(position (create GoalA) -13.8 0)",
                  "(position (create GoalB) 13.8 0)",
                  "(position (create Ball) 0 0)",
                  "(for 5 (create PlayerA))",
                  "(for 5 (create PlayerB))",
                  "(foreach PlayerA (position #0 (uniform -13 -1) (uniform -10 10)))",
                  "(foreach PlayerB (position #0 (uniform 1 13) (uniform -10 10)))"],
    },
    "Dodgeball": {
        "templates": ["Ball", "Citizen", "Thrower"], "player": "Thrower", "tiles": False,
        "Ball": {"onCollision": "(if (Citizen #0) (reward 1.0) (Thrower #0) (putOn self #0))"},
        "Citizen": {
            "vars": [("let", "r", "coin")],
            "policy": "(if (< (raydist dir) 1.0) (if r (go left) (go right)) (go randomDirection))",
        },
        "Thrower": {
            "onUse": "(throw self dir)",
            "vars": [("sensor", "target", "(closest self Citizen all)"),
                     ("sensor", "ball", "(closest self Ball all)"),
                     ("sensor", "targetAhead", "(== target (beamcast dir))")],
            "functions": ["aligned"],
            "patterns": ["(dir ball)", "(== none target)", "(== target ball)"],
            "policy": "(if (aligned (to target) (to ball)) (if (< (x2 constant) (distance target ball)) (if targetAhead (go (left (- (to target) (dir self)))) use) (goto ball)) (if (< constant (distance target ball)) (if targetAhead use (goto target)) (go (- (left (to ball)) (from ball)))))",
            "alternatives": [
                "(if (== none ball) use (go (to ball)))",
                "(if targetAhead (go (dir target)) (if (== none ball) (if (< 0.75 (distance self target)) (goto target) use) (goto ball)))",
            ],
        },
        "setup": ["(create Ball)", "(create Citizen)", "(create Thrower)"],
    },
    "ProtectTheChild": {
        "templates": ["Sweet", "Child", "Parent"], "player": "Parent", "tiles": False,
        "Sweet": {"onCollision": "(if\n\t\t(Child #0) (destroy self)\n\t\t(Parent #0)\t(putOn self #0)\n\t)"},
        "Child": {"vars": [("sensor", "sweet", "(closest self Sweet all)")], "policy": "(goto sweet)"},
        "Parent": {
            "onUse": "drop",
            "vars": [("sensor", "child", "(closest self Child all)"),
                     ("sensor", "sweet", "(closest child Sweet all)"),
                     ("sensor", "empty", "(== none equipped)")],
            "patterns": ["(== none sweet)", "(== none child)", "(== child sweet)", "(dir sweet)"],
            "policy": "(go (dir self))",
            "alternatives": [
                "(if empty (goto sweet) (if (< (distance self child) (distance child sweet)) (if (< (distance self sweet) (distance child sweet)) (go (from sweet)) (go (right (to sweet)))) use))",
                "(if empty (goto sweet) (if (< (distance self child) (distance child sweet)) (go (- (right (to sweet)) (dir self))) use))",
                "(if empty (goto sweet) (< constant (distance self child)) use (go (from child)))",
                "(if empty (go (- (dir self) (from sweet))) (if (< (distance self child) (distance child sweet)) (go (- (left (dir self)) (to sweet))) use))",
            ],
        },
        "onFrame": "(reward (amount Sweet))",
        "setup": ["(create Child)", "(create Parent)", "(for 10 (create Sweet))"],
    },
    "Vacuum": {
        "templates": ["Robot"], "player": "Robot", "tiles": True,
        "Robot": {
            "functions": ["raydist"],
            "onFrame": '(if (changeTileTo "E") (reward 1.0))',
            "policy": "(if (< (x2 constant) (raydist (dir self))) (go (- (left (dir self)) (maxDirection (* (raydist (left (- #0 (dir self)))) (raydist (left (- (dir self) #0))))))) (go (- (maxDirection (* (raydist #0) (* (alignment #0 (left (dir self))) (raydist (left (- (dir self) #0)))))) (dir self))))",
            "alternatives": ["(go (dir self))"],
        },
        "setup": ["(create Robot)"],
    },
    "Lawnmower": {
        "templates": ["Robot"], "player": "Robot", "tiles": True,
        "Robot": {
            "functions": ["tile", "raydist"],
            "onFrame": '(if (changeTileTo "E") (reward 1.0))',
            "policy": "(if (tile (maxDirection (raydist #0))) (go (left (- (maxDirection (* (raydist #0) (alignment #0 (left (dir self))))) (dir self)))) (if (tile (dir self)) (go (dir self)) (go (maxDirection (raydist #0)))))",
            "alternatives": [
                "(go (dir self))",
                "(if (tile (dir self)) (go (maxDirection (* (raydist #0) (alignment #0 (dir self))))) (go (- (maxDirection (raydist (left (- (dir self) #0)))) (dir self))))",
            ],
        },
        "setup": ["(create Robot)"],
    },
    "Chase": {
        "templates": ["Button", "Robot"], "player": "Robot", "tiles": False,
        "Button": {
            "onCollision": "(if (Robot #0) (reward 1.0))",
            "vars": [("let", "r", "coin")],
            "policy": "(if (< (raydist dir) 1.0) (if r (go (left dir)) (go (right dir))) (go randomDirection))",
        },
        "Robot": {
            "vars": [("sensor", "goal", "(closest self Button all)")],
            "functions": ["raydist"],
            "patterns": ["(== none goal)"],
            "policy": "(if (< (raydist (to goal)) (x2 (raydist (dir self)))) (go (- (dir goal) (to goal))) (if (< constant (raydist (dir self))) (go (- (dir goal) (dir self))) (goto goal)))",
            "alternatives": [
                "(go (dir self))",
                "(go (maxDirection (* (raydist #0) (* (square (alignment #0 (to goal))) (alignment #0 (- (dir goal) (to goal)))))))",
                "(go (maxDirection (* (raydist #0) (* (alignment #0 (from goal)) (square (alignment #0 (- (dir goal) (from goal))))))))",
            ],
        },
        "setup": ["(create Button)", "(create Robot)"],
    },
    "ButtonCheese": {
        "templates": ["Cheese", "Button", "Mouse"], "player": "Mouse", "tiles": False,
        "Cheese": {}, "Button": {},
        "Mouse": {
            "onCollision": "(if\n\t\t(Button #0)\t(create Cheese)\n\t\t(Cheese #0)\t(seq (destroy #0) (reward 1.0))\n\t)",
            "vars": [("sensor", "cheese", "(closest self Cheese all)"),
                     ("sensor", "button", "(closest self Button all)"),
                     ("sensor", "n", "(near self button)")],
            "required": ["cheese", "button"],
            "functions": ["raydist"],
            "patterns": ["(== none button)", "(== button cheese)", "(dir button)", "(dir cheese)"],
            "policy": "(go dir)",
            "alternatives": [
                "(if (== none cheese) (goto button) (goto cheese))",
                "(go (maxDirection (* (raydist #0) (alignment #0 (to button)))))",
                "(if n (if (< constant (raydist (right (dir self)))) (go (- (right (dir self)) (to button))) (go (left (to cheese)))) (if (< constant (distance self cheese)) (goto button) (goto cheese)))",
                "(if (near self button) (go (right (to button))) (if (< (distance self button) (distance self cheese)) (goto button) (goto cheese)))",
                "(if (< (distance self cheese) (x2 (distance self button))) (goto cheese) (if n (go (right (to button))) (goto button)))",
            ],
        },
        "setup": ["(create Mouse)", "(create Button)"],
    },
    "ButtonCats": {
        "templates": ["Button", "Mouse", "Cat"], "player": "Mouse", "tiles": False,
        "Button": {"onCollision": "(reward 1.0)"},
        "Mouse": {
            "onCollision": MOUSE_COLLIDES_CAT,
            "vars": [("sensor", "button", "(closest self Button all)"),
                     ("sensor", "cat", "(closest self Cat all)"),
                     ("sensor", "n", "(near self button)")],
            "functions": ["turn", "raydist", "rundist"],
            "patterns": ["(== none button)", "(== none cat)", "(== button cat)", "(dir button)"],
            "policy": "(if n (if (< constant (distance self cat)) (goto cat) (go (left (maxDirection (raydist (left (- (dir cat) #0))))))) (go (maxDirection (* (raydist #0) (* (rundist #0 Cat) (alignment #0 (- (to cat) (from button))))))))",
            "alternatives": ["(go (dir self))"],
        },
        "Cat": CAT,
        "setup": ["(position (create Button) 0 0)",
                  "(position (create Mouse) (uniform -4.5 -1.0) (uniform -4.5 4.5))",
                  "(for 5 (position (create Cat) (uniform 1.0 4.5) (uniform -4.5 4.5)))"],
    },
    "ButtonCheeseCats": {
        "templates": ["Cheese", "Button", "Mouse", "Cat"], "player": "Mouse", "tiles": False,
        "Cheese": {},
        "Button": {"onCollision": "(create Cheese)"},
        "Mouse": {
            "onCollision": "(if\n\t\t(Cheese #0) (seq (destroy #0) (reward 1.0))\n\t\t(Cat #0) (damage self 1.0 #0)\n\t)",
            "vars": [("sensor", "cheese", "(closest self Cheese all)"),
                     ("sensor", "button", "(closest self Button all)"),
                     ("sensor", "cat", "(closest self Cat all)"),
                     ("sensor", "n", "(near self button)")],
            "functions": ["raydist", "turn", "rundist"],
            "patterns": ["(== none button)", "(== none cat)", "(== cheese button)", "(== button cat)",
                         "(== cheese cat)", "(dir button)", "(dir cheese)"],
            # the file has two uncommented policies; the later one overwrites
            "policy": "(if (< constant (distance self cheese)) (if n (go (dir cat)) (go (maxDirection (rundist #0 Cat)))) (goto cheese))",
            "alternatives": [
                "(go (dir self))",
                "(if (== none cheese) (go (- (maxDirection (rundist #0 Cat)) (to cat))) (if (< (rundist (from cheese) Cheese) (x2 (raydist (left (- (dir self) (to cheese)))))) (if (< (x2 constant) (raydist (right (to cheese)))) (go (right (to cheese))) (goto cheese)) (if (< (distance self button) (raydist (from cheese))) (goto cheese) (go (right (dir cat))))))",
                "(if (< (raydist (dir self)) (x2 (distance self cat))) (if n (goto cat) (goto button)) (go (from cat)))",
            ],
        },
        "Cat": CAT,
        "setup": ["(position (create Button) 0 0)",
                  "(position (create Mouse) 1 0)",
                  "(for 2 (position (create Cat) (* 4 randomDirection)))"],
    },
    "MouseCheeseCats": {
        "templates": ["Cheese", "Mouse", "Cat"], "player": "Mouse", "tiles": False,
        "Cheese": {"onCollision": "(if (Mouse #0) (seq (destroy self) (reward 1.0) (create Cheese)))"},
        "Mouse": {
            "onCollision": MOUSE_COLLIDES_CAT,
            "vars": [("sensor", "cheese", "(closest self Cheese all)"),
                     ("sensor", "cat", "(closest self Cat all)")],
            "functions": ["turn", "raydist", "rundist"],
            "patterns": ["(== none cat)", "(== none cheese)", "(== cheese cat)", "(dir cheese)"],
            "policy": "(if (< (rundist (dir self) Cat) (rundist (to cheese) Cheese)) (if (< constant (x2 (raydist (to cat)))) (go (maxDirection (rundist #0 Cat))) (go (from cheese))) (if (< constant (raydist (from cheese))) (goto cheese) (go (- (maxDirection (raydist #0)) (to cheese)))))",
            "alternatives": [
                "(go (dir self))",
                "(if (< (raydist (left (dir cat))) (raydist (left (- (to cat) (dir self))))) (goto cheese) (go (right (maxDirection (raydist #0)))))",
            ],
        },
        "Cat": CAT,
        "setup": ["(position (create Mouse) 0 0)",
                  "(for 10 (position (create Cat) (* 4 randomDirection)))",
                  "(create Cheese)"],
    },
    "Pathfinding": {
        "templates": ["Cheese", "Robot"], "player": "Robot", "tiles": False,
        "Cheese": {},
        "Robot": {
            "onCollision": "(if (Cheese #0) (seq (destroy #0) (reward 1.0) (create Cheese)))",
            "vars": [("sensor", "goal", "(closest self Cheese all)"),
                     ("sensor", "s", "(sees self goal)")],
            "functions": ["raydist", "gap"],
            "patterns": ["(== none goal)", "(dir goal)"],
            "policy": "(go (dir self))",
            "alternatives": [
                "(if (< constant (x2 (raydist (dir self)))) (goto goal) (if (< (distance self goal) (x2 (raydist (to goal)))) (goto goal) (go (maxDirection (* (raydist #0) (* (alignment #0 (to goal)) (alignment #0 (- (right (to goal)) (from goal)))))))))",
            ],
        },
        "setup": ["(create Cheese)", "(create Robot)"],
    },
    "Seek": {
        "templates": ["Cheese", "Robot"], "player": "Robot", "tiles": True,
        "Cheese": {},
        "Robot": {
            "onFrame": '(changeTileTo "E")',
            "onCollision": '(if (Cheese #0) (seq (destroy #0) (reward 1.0) (create Cheese) (par "E" "G")))',
            "vars": [("sensor", "goal", "(closest self Cheese allVisible)")],
            "functions": ["tile", "raydist", "gap"],
            "patterns": ["(dir goal)"],
            "policy": "(if (tile (to goal)) (go (- (maxDirection (gap #0)) (maxDirection (* (raydist #0) (gap (left (- (to goal) #0))))))) (goto goal))",
            "alternatives": [
                "(go (dir self))",
                "(if (== none goal) (go (maxDirection (gap #0))) (go (to goal)))",
            ],
        },
        "setup": ["(create Cheese)", "(create Robot)"],
    },
    "Hide": {
        "templates": ["Citizen", "Ghost"], "player": "Ghost", "tiles": False,
        "Citizen": {
            "vars": [("sensor", "ghost", "(closest self Ghost all)")],
            "policy": "(if (sees self ghost) (goto ghost) (go (- (maxDirection (* (gap #0) (* (alignment #0 (dir self)) (alignment #0 (to ghost))))) (dir self))))",
        },
        "Ghost": {
            "vars": [("sensor", "citizen", "(closest self Citizen allVisible)")],
            "functions": ["raydist", "gap", "turn"],
            "patterns": ["(dir citizen)"],
            "policy": "(if (< constant (x2 (raydist (left (- (dir self) (to citizen)))))) (go (- (maxDirection (* (gap #0) (raydist (left (- #0 (dir self)))))) (from citizen))) (go (- (maxDirection (* (gap #0) (raydist (left (- (dir self) #0))))) (from citizen))))",
            "alternatives": [
                "(go (dir self))",
                "(if (!= citizen none) (go (maxDirection (* (gap #0) (alignment (from citizen) #0)))) (go dir))",
                "(go (maxDirection (* (raydist #0) (* (gap #0) (* (alignment #0 (dir self)) (alignment #0 (- (dir self) (to citizen))))))))",
            ],
            # commented out in the file, with an undefined name: must fail
            "bad": ["(if (< f075 (distance self citizen)) (go (maxDirection (* (gap #0) (alignment #0 (dir self))))) (go (left (dir self))))"],
        },
        "onFrame": "(foreach Citizen (foreach Ghost (if (not (sees #0 #1)) (reward 1.0))))",
        "setup": ["(create Citizen)", "(create Ghost)"],
    },
}
