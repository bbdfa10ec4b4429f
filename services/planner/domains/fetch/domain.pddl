; The SRS fetch-and-carry domain (thesis Fig. 6.2): move near a workspace, search it, move near
; the object, grasp it, put it on the tray, bring it to the user.  The KB supplies the initial
; state in this vocabulary; robot-near is internal (the robot stands at the object's grasp pose).
; Moving costs the straight-line distance in centimetres between the two locations' positions on the
; map (the KB's geometry), so the cheapest plan searches the nearest workspace; the other actions are
; free.  Without positions the problem has no metric and every action costs 1.  The planner tries a
; believed workspace first whatever its distance (fetch.py).
(define (domain fetch)
  (:requirements :strips :typing :negative-preconditions :action-costs)
  (:types item location - object
          workspace place - location)
  (:predicates
    (robot-at ?l - location)            ; the base is near this workspace or place
    (robot-near ?i - item)              ; the base is in the grasp region of this item
    (candidate ?i - item ?w - workspace) ; the KB says the item may be on this workspace
    (believed ?i - item ?w - workspace)  ; the KB's estimate, no search for the item has failed yet
    (located ?i - item ?w - workspace)   ; the item was detected on this workspace
    (gripper-empty)
    (holding ?i - item)
    (on-tray ?i - item)
    (delivered ?i - item)
    (user-at ?p - place))
  (:functions (total-cost) - number
              (distance ?a ?b - location) - number)

  ; move(base, near, workspace_of(Item))
  (:action move-to-workspace
    :parameters (?i - item ?w - workspace ?from - location)
    :precondition (and (robot-at ?from) (candidate ?i ?w) (not (robot-at ?w)))
    :effect (and (robot-at ?w) (not (robot-at ?from)) (increase (total-cost) (distance ?from ?w))))

  ; search(Item)
  (:action search
    :parameters (?i - item ?w - workspace)
    :precondition (and (robot-at ?w) (candidate ?i ?w) (gripper-empty))
    :effect (located ?i ?w))

  ; move(base, near, Item)
  (:action move-to-object
    :parameters (?i - item ?w - workspace ?from - location)
    :precondition (and (robot-at ?from) (located ?i ?w) (not (robot-near ?i)))
    :effect (and (robot-near ?i) (not (robot-at ?from)) (increase (total-cost) (distance ?from ?w))))

  ; grasp(Item): the base stays near the workspace the item leaves
  (:action grasp
    :parameters (?i - item ?w - workspace)
    :precondition (and (robot-near ?i) (located ?i ?w) (gripper-empty))
    :effect (and (holding ?i) (robot-at ?w)
                 (not (gripper-empty)) (not (located ?i ?w)) (not (robot-near ?i))))

  ; put_on_tray(Item)
  (:action put-on-tray
    :parameters (?i - item)
    :precondition (holding ?i)
    :effect (and (on-tray ?i) (gripper-empty) (not (holding ?i))))

  ; move(base, near, User)
  (:action move-to-user
    :parameters (?from - location ?p - place)
    :precondition (and (robot-at ?from) (user-at ?p) (not (robot-at ?p)))
    :effect (and (robot-at ?p) (not (robot-at ?from)) (increase (total-cost) (distance ?from ?p))))

  ; deliver(Item)
  (:action deliver
    :parameters (?i - item ?p - place)
    :precondition (and (on-tray ?i) (robot-at ?p) (user-at ?p))
    :effect (and (delivered ?i) (not (on-tray ?i)))))
