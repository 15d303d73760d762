<!-- A mimic joint (a_joint) that comes before its leader (b_joint) in the tree: pinocchio cannot
     model it; dynmanip loads the file once it is locked.  Not a real robot. -->
<robot name="order">
 <link name="base"/>
 <link name="a_link"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"/></inertial></link>
 <link name="b_link"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01"/></inertial></link>
 <link name="c_link"><inertial><mass value="1"/><origin xyz="0.2 0 0"/><inertia ixx="0.01" iyy="0.01" izz="0.01"/></inertial></link>
 <joint name="a_joint" type="revolute"><parent link="base"/><child link="a_link"/><axis xyz="0 0 1"/><limit effort="5" velocity="1" lower="-1" upper="1"/><mimic joint="b_joint"/></joint>
 <joint name="b_joint" type="revolute"><parent link="base"/><child link="b_link"/><origin xyz="0.1 0 0"/><axis xyz="0 0 1"/><limit effort="5" velocity="1" lower="-1" upper="1"/></joint>
 <joint name="c_joint" type="revolute"><parent link="b_link"/><child link="c_link"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit effort="5" velocity="1" lower="-1" upper="1"/></joint>
</robot>
